"""gear package."""
