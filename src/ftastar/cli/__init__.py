"""The ``ftastar`` command line."""
