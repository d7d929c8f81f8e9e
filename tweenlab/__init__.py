"""tweenlab: the command line and the experiments that tie interp, raster and imaging together."""
__version__ = "0.1.0"
