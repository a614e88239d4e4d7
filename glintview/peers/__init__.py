"""Data of the peer glint methods (shaders/glints/chermain20.glsl, deliot23.glsl), made by glintview's own code.

``dictionary``: Chermain et al. 2020's multiscale 1D slope distributions;
``noise``: Deliot & Belcour 2023's slope-space random numbers. Each is a
texture generator for a method file's ``@texture`` line (glintview/textures.py).
"""
