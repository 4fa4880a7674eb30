"""File formats: pure dump/load functions (text in, text out)."""
