"""Glints in motion: sequences along a camera path, a light path, a texture slide or a parameter ramp.

One concept per module:

* ``keyframes``: keyframe tracks, linear or Catmull-Rom through their keys (no GL)
* ``table``: the scene file's ``[animation]`` table, declared once (validation and docs/scene-reference.md)
* ``motion``: what changes from frame to frame (orbit, dolly, camera path, light path, slide, ramp)
* ``panels``: the compared methods or settings (``--compare``) and how their images are put side by side
* ``burn``: names and a machine-readable frame counter burnt into frames
* ``encode``: the writers (.mp4, .webm, .gif, a folder of .png or .exr frames), written to a temporary
  name and renamed, so a crash never leaves a half-written output
* ``progress``: the progress line (frames done, time left)
* ``sequence``: the render loop, finishing the file with the frames so far on Ctrl-C
* ``exhibits``: the study's stability figures as short videos and flicker maps

The per-pixel flicker map itself is glintview/flickermap.py.
"""
