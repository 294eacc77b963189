"""prochouse package."""
