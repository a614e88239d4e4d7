"""The look-development viewer (``glintview view``): one module per concept.

* ``app``: the window and main loop (all GL work on that thread)
* ``backend``: imgui-bundle's glfw backend with cached window sizes and an event count
* ``options``: the options, and the checks made before a window opens
* ``model``: the scene and the A/B values; constraints (alpha_l < alpha_g) become hints
* ``orbit``: the free orbit camera (orbit, pan, zoom), from and to scene cameras
* ``sliders``: slider position <-> value from the declaration (log/linear); ``apply_slider``
* ``layout``: which declared parameters go in which panel section
* ``widgets``: one imgui widget per parameter
* ``panel``: the side panel
* ``compare``: the A/B split (scissor boxes, divider)
* ``legend``: the colour legend of the debug views, from glintview.views
* ``timings``: the implot per-pass chart, frame rate, CPU per frame
* ``refine``: reduced resolution while dragging on a software rasterizer, refined when idle
* ``reload``: hot reload bookkeeping: problems with file:line, save-to-image latency
* ``present``: the last good image, the offscreen composite, screenshots
* ``presets``: presets saved and loaded as TOML scene files, atomically
* ``script``: scripted mode's frame-indexed actions
"""
