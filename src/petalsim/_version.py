"""The package version (kept apart from the package root so that any module can read it without
importing the whole public API)."""
__version__ = "0.1.0"
