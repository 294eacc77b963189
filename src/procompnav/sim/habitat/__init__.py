"""habitat package."""
