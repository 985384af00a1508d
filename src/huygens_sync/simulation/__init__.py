"""The exact event-driven simulator of the full impulsive model."""
