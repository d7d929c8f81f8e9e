"""The one exception type of imaging: bad input, named precisely."""
from __future__ import annotations


class ImageError(ValueError):
    """An image, size, scale, mode, boundary or array the imaging functions cannot use.

    The message names the file, argument or value at fault; the command line turns
    it into one line on stderr and exit status 2.
    """
