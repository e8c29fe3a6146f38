"""The package version, on the lowest floor so that any module (model files record it) can read
it without importing the package root."""

__version__ = "0.1.0"
