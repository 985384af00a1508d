"""The package's own warning class (tests turn it into an error)."""


class HuygensSyncWarning(UserWarning):
    """Something in a result deserves a second look (e.g. a numerically delicate case)."""
