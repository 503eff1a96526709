"""The build's one step beyond pyproject.toml: the optional compiled kernels.

`orbitview.mesh._kernels` and `orbitview.mesh._distance` (Cython, typed memoryviews, no
numpy headers) are built where a C compiler works. Where none does (or it fails), the
install goes on without them and orbitview uses its numpy path; `orbitview --version`
says which one is in use.
"""

import sys

from Cython.Build import cythonize
from setuptools import Extension, find_packages, setup
from setuptools.command.build_ext import build_ext

KERNELS = Extension("orbitview.mesh._kernels", ["src/orbitview/mesh/_kernels.pyx"])
DISTANCE = Extension("orbitview.mesh._distance", ["src/orbitview/mesh/_distance.pyx"])


class OptionalBuildExt(build_ext):
    """build_ext that never fails the install: a kernel that does not build is skipped."""

    def build_extension(self, ext: Extension) -> None:
        if self.compiler.compiler_type == "unix":
            # No fused multiply-adds: the kernels' float32 dot products then round as
            # numpy's do, so both paths take the same crease decisions.
            ext.extra_compile_args = ["-O3", "-ffp-contract=off"]
        try:
            super().build_extension(ext)
        except Exception as error:  # no compiler, or a broken one: the numpy path serves
            print(
                f"orbitview: not building the compiled kernels ({error}); "
                "the numpy path will be used",
                file=sys.stderr,
            )


setup(
    # pyproject.toml maps these two onto the top-level shaders/ and assets/ folders.
    packages=[*find_packages("src"), "orbitview.shaders", "orbitview.assets"],
    ext_modules=cythonize(
        [KERNELS, DISTANCE], compiler_directives={"language_level": "3"}, quiet=True
    ),
    cmdclass={"build_ext": OptionalBuildExt},
)
