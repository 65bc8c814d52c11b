"""Runs the Python package's tests with pytest; exit 77 (ctest: skipped) when
numpy or pytest is missing from this Python."""
import sys

try:
    import numpy  # noqa: F401
    import pytest
except ImportError as missing:
    print(f"skipped: {missing}")
    sys.exit(77)

sys.exit(pytest.main(["-q", *sys.argv[1:]]))
