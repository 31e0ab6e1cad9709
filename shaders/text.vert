#version 330 core
// Glyph quads (two triangles each, built on the CPU, already rotated for vertical labels),
// textured from the FreeType glyph atlas.
uniform vec2 u_viewport;

layout(location = 0) in vec2 a_position;  // pixels
layout(location = 1) in vec2 a_uv;        // atlas texels, normalised
layout(location = 2) in vec4 a_colour;

out vec2 v_uv;
flat out vec4 v_colour;

void main() {
    v_uv = a_uv;
    v_colour = a_colour;
    gl_Position = vec4(2.0 * a_position / u_viewport - 1.0, 0.0, 1.0);
}
