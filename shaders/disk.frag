#version 330 core
// Coverage of a disk of radius r with an optional outline ring: a linear ramp one pixel wide
// across each edge (analytic antialiasing), or a hard step when NO_SMOOTH is defined (used with
// multisampling, and to show what antialiasing buys).
in vec2 v_local;
flat in vec2 v_radius;
flat in vec4 v_fill;
flat in vec4 v_edge;
out vec4 o_colour;

float inside(float signed_distance) {  // > 0 inside
#ifdef NO_SMOOTH
    return signed_distance >= 0.0 ? 1.0 : 0.0;
#else
    return clamp(signed_distance + 0.5, 0.0, 1.0);
#endif
}

void main() {
    float d = length(v_local);
    float cover = inside(v_radius.x - d);
    if (cover <= 0.0) discard;
    float core = v_radius.y > 0.0 ? inside(v_radius.x - v_radius.y - d) : 1.0;
    vec4 c = mix(v_edge, v_fill, core);
    o_colour = vec4(c.rgb, c.a * cover);
}
