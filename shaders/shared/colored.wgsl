// A pixel's packed sRGB colour applied to its material, as the lighting pass and the transparent layers both do.
//
// The including shader declares `srgb_table` (src/texture.rs's srgb8_table_f32, a uniform of 64 vec4).
// sRGB code k → linear, the f32 nearest the exact value (src/texture.rs's
// srgb8_table_f32: a table, as pow's error is loose in WGSL and on llvmpipe).

fn srgb8_to_linear(code: u32) -> f32 {
    return srgb_table[code >> 2u][code & 3u];
}

// The material at a pixel of colour c: K_a·c, K_d·c, K_s + tint·(c − 1).
fn colored(m: Material, packed: u32) -> Material {
    let c = vec3<f32>(
        srgb8_to_linear(packed & 255u),
        srgb8_to_linear((packed >> 8u) & 255u),
        srgb8_to_linear((packed >> 16u) & 255u),
    );
    var out = m;
    out.ka = m.ka * c;
    out.kd = m.kd * c;
    out.ks = m.ks + m.ks_tint * (c - 1.0);
    return out;
}
