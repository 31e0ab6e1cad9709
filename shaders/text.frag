#version 330 core
// FreeType renders antialiased coverage into the atlas's red channel; it becomes alpha here.
uniform sampler2D u_atlas;
in vec2 v_uv;
flat in vec4 v_colour;
out vec4 o_colour;

void main() {
    float cover = texture(u_atlas, v_uv).r;
    if (cover <= 0.0) discard;
    o_colour = vec4(v_colour.rgb, v_colour.a * cover);
}
