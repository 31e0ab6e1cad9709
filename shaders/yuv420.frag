#version 330 core
// RGBA frame -> yuv420p in one R8 target of width w and height h + h/2: rows [0, h) are the Y
// plane, rows [h, h + h/2) hold the U plane in columns [0, w/2) and V in [w/2, w). One read-back
// then gives all three planes at 1.5 bytes a pixel instead of 4, and the conversion runs on the
// rasteriser's threads instead of costing the encoder ~2.5 ms a frame in swscale.
// BT.709, limited range (Y 16..235, Cb/Cr 16..240), as the movie is tagged (render/video.cpp).
// Chroma is the mean of each 2x2 block, as swscale's bilinear 2:1 downscale gives.
uniform sampler2D u_frame;  // the frame, row 0 = image top
uniform ivec2 u_size;       // w, h of the frame
out float o_value;

const vec3 kY = vec3(0.2126, 0.7152, 0.0722);

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    int w = u_size.x, h = u_size.y;
    if (p.y < h) {
        vec3 c = texelFetch(u_frame, p, 0).rgb;
        o_value = (16.0 + 219.0 * dot(kY, c)) / 255.0;
        return;
    }
    int half_w = w / 2;
    bool is_v = p.x >= half_w;
    ivec2 q = ivec2((is_v ? p.x - half_w : p.x) * 2, (p.y - h) * 2);
    vec3 c = 0.25 * (texelFetch(u_frame, q, 0).rgb + texelFetch(u_frame, q + ivec2(1, 0), 0).rgb +
                     texelFetch(u_frame, q + ivec2(0, 1), 0).rgb + texelFetch(u_frame, q + ivec2(1, 1), 0).rgb);
    float y = dot(kY, c);
    // Cb = (B - Y) / 1.8556, Cr = (R - Y) / 1.5748 for BT.709.
    float chroma = is_v ? (c.r - y) / 1.5748 : (c.b - y) / 1.8556;
    o_value = (128.0 + 224.0 * chroma) / 255.0;
}
