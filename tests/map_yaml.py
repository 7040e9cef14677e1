"""map_server YAML text for tests that write their own maps."""

THRESHOLDS = "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
"""The fields map_server requires beside image, resolution and origin (a misspelt one is missing)."""


def map_yaml(image: str, resolution: float = 0.05, extra: str = "") -> str:
    """A complete map YAML naming `image` at `resolution` [m/cell], origin 0, plus `extra` lines."""
    return f"image: {image}\nresolution: {resolution}\norigin: [0, 0, 0]\n{THRESHOLDS}{extra}"
