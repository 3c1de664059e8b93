"""The one compiled part of scara: the input check of Robot's fast paths.

Everything else is in pyproject.toml. The extension is optional: without a C compiler
(or numpy's headers) the build goes on without it, and scara uses the same check
written in Python (about 0.15 us a call slower; ``scara.checks.COMPILED_CHECK`` says
which one is in use).
"""

import numpy
from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "scara._fastcheck",
            ["scara/_fastcheck.c"],
            include_dirs=[numpy.get_include()],
            optional=True,
        )
    ]
)
