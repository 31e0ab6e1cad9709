#version 330 core
// Coverage of a capsule (round caps) or a rectangle (butt caps) around a segment, with the same
// one-pixel ramp as disk.frag (or a hard step with NO_SMOOTH).
in vec2 v_local;
flat in float v_length;
flat in vec2 v_shape;
flat in vec4 v_colour;
out vec4 o_colour;

float inside(float signed_distance) {
#ifdef NO_SMOOTH
    return signed_distance >= 0.0 ? 1.0 : 0.0;
#else
    return clamp(signed_distance + 0.5, 0.0, 1.0);
#endif
}

void main() {
    float hw = v_shape.x;
    float cover;
    if (v_shape.y > 0.5) {
        float along = min(v_local.x, v_length - v_local.x);
        cover = inside(hw - abs(v_local.y)) * inside(along);
    } else {
        float beyond = max(max(-v_local.x, v_local.x - v_length), 0.0);
        cover = inside(hw - length(vec2(beyond, v_local.y)));
    }
    if (cover <= 0.0) discard;
    o_colour = vec4(v_colour.rgb, v_colour.a * cover);
}
