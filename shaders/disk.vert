#version 330 core
// Instanced disks in pixel coordinates (origin top-left, y down). One quad per disk, drawn as a
// 4-vertex triangle strip built from gl_VertexID; the quad is one pixel larger than the disk so
// the antialiased edge has room.
uniform vec2 u_viewport;  // frame size in pixels

layout(location = 0) in vec2 a_centre;   // pixels
layout(location = 1) in vec2 a_radius;   // x: radius, y: outline width, pixels
layout(location = 2) in vec4 a_fill;
layout(location = 3) in vec4 a_edge;

out vec2 v_local;  // offset from the centre, pixels
flat out vec2 v_radius;
flat out vec4 v_fill;
flat out vec4 v_edge;

void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;
    float extent = a_radius.x + 1.0;
    v_local = corner * extent;
    v_radius = a_radius;
    v_fill = a_fill;
    v_edge = a_edge;
    vec2 p = a_centre + v_local;
    // y is not flipped: framebuffer row 0 holds the top of the image, so glReadPixels returns
    // the image top row first with no copy.
    gl_Position = vec4(2.0 * p / u_viewport - 1.0, 0.0, 1.0);
}
