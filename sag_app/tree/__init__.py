"""tree package."""
