"""navigation package."""
