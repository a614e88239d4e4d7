#version 410 core
// Depth pre-pass: only depth is written, so that the costly shading pass
// runs once per pixel whatever the overdraw.
void main() {}
