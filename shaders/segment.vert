#version 330 core
// Instanced thick line segments in pixel coordinates: walls, plot axes, ticks, curves, error
// bars and filled rectangles (a butt-capped segment). The quad covers the segment, its caps and
// one pixel of antialiasing margin.
uniform vec2 u_viewport;

layout(location = 0) in vec4 a_ends;    // (x0, y0, x1, y1), pixels
layout(location = 1) in vec2 a_shape;   // x: half width, pixels; y: 0 round caps, 1 butt caps
layout(location = 2) in vec4 a_colour;

out vec2 v_local;  // x along the segment from its start, y across it, pixels
flat out float v_length;
flat out vec2 v_shape;
flat out vec4 v_colour;

void main() {
    vec2 a = a_ends.xy, b = a_ends.zw;
    float len = length(b - a);
    vec2 u = len > 0.0 ? (b - a) / len : vec2(1.0, 0.0);
    vec2 n = vec2(-u.y, u.x);
    float across = a_shape.x + 1.0;
    float cap = a_shape.y > 0.5 ? 1.0 : across;
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
    float s = mix(-cap, len + cap, corner.x);
    float t = mix(-across, across, corner.y);
    v_local = vec2(s, t);
    v_length = len;
    v_shape = a_shape;
    v_colour = a_colour;
    vec2 p = a + u * s + n * t;
    gl_Position = vec4(2.0 * p / u_viewport - 1.0, 0.0, 1.0);
}
