//! Textured glTF materials: a 2×2 checker quad the tests write (each texel in
//! its quarter; repeat, clamp, mirrored repeat; KHR_texture_transform; the
//! second texture coordinate set), mipmaps, vertex colours, alpha MASK and
//! BLEND, emission, the GPU against the f64 reference on textured scenes, and
//! each kind of bad texture.

mod common;

use common::gltf_writer::{data_uri, Doc};
use glam::DVec3;
use serde_json::json;
use tilelight::gltf::{load_slice, LoadOptions};
use tilelight::low_level::reference::SurfaceMaterial;
use tilelight::low_level::texture::{downsample, mip_count, srgb8_to_linear};
use tilelight::scene::*;
use tilelight::{Error, RenderSettings, SpecularModel};

/// The checker's texels, row-major from the top-left: red, green, blue, grey (sRGB bytes, alpha).
const TEXELS: [[u8; 4]; 4] = [[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255], [200, 200, 200, 255]];

fn png(w: u32, h: u32, rgba: &[u8]) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    image::RgbaImage::from_raw(w, h, rgba.to_vec()).unwrap().write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

const GL_WRAP_REPEAT: u32 = 10497;
const GL_CLAMP: u32 = 33071;
const GL_MIRRORED: u32 = 33648;
const GL_NEAREST: u32 = 9728;

/// A glTF file: a quad filling an orthographic 2×2 view (x, y ∈ [−1, 1] at z = 0,
/// facing the camera), UV (lo.x, lo.y) at its top-left and (hi.x, hi.y) at its
/// bottom-right, the checker as its base colour texture (nearest, `wrap`), and a
/// directional light along −Z of D = 1 (no ambient, no specular): a pixel's HDR
/// value is its texel's linear colour.
fn quad(lo: [f32; 2], hi: [f32; 2], wrap: u32) -> Doc {
    let json = json!({
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"mesh": 0},
            {"camera": 0, "translation": [0, 0, 2]},
            {"extensions": {"KHR_lights_punctual": {"light": 0}}},
        ],
        "cameras": [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "color": [1, 1, 1], "intensity": 1,
             "extras": {"ambient": 0, "diffuse": 1, "specular": 0}},
        ]}},
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0},
                       "extras": {"kd": 1, "ks": 0, "shininess": 1}}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": GL_NEAREST, "minFilter": GL_NEAREST, "wrapS": wrap, "wrapT": wrap}],
        "images": [{"uri": data_uri("image/png", &png(2, 2, TEXELS.as_flattened()))}],
        "accessors": [],
        "bufferViews": [],
    });
    let mut q = Doc::from_json(json);
    let pos = q.floats(&[[-1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [1.0, -1.0, 0.0]], "VEC3");
    let nrm = q.floats(&[[0.0, 0.0, 1.0]; 4], "VEC3");
    let uv = q.floats(&[[lo[0], lo[1]], [hi[0], lo[1]], [lo[0], hi[1]], [hi[0], hi[1]]], "VEC2");
    let view = q.view(&[0u16, 2, 1, 1, 2, 3].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<u8>>());
    let idx = q.push("accessors", json!({"bufferView": view, "componentType": 5123, "count": 6, "type": "SCALAR"}));
    q.json["meshes"] = json!([{"primitives": [{
        "attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, "indices": idx, "material": 0,
    }]}]);
    q
}

fn load(q: &Doc, options: &LoadOptions) -> tilelight::gltf::Loaded {
    load_slice(&q.embedded(), None, "quad.gltf", options).unwrap_or_else(|e| panic!("{e}"))
}

const W: u32 = 64;

/// Renders a quad file (scene ambient 0) at W×W; checks it against the f64 reference.
fn render(name: &str, q: &Doc) -> (common::Rendered, Scene) {
    let mut s = load(q, &LoadOptions::default()).scene;
    s.ambient = DVec3::ZERO;
    let r = common::render(&s, RenderSettings::default(), W, W);
    common::assert_matches(name, &r, 1);
    (r, s)
}

fn hdr(r: &common::Rendered, x: u32, y: u32) -> DVec3 {
    let p = r.hdr.pixels[(y * r.hdr.width + x) as usize];
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

fn linear(t: [u8; 4]) -> DVec3 {
    DVec3::new(srgb8_to_linear(t[0]), srgb8_to_linear(t[1]), srgb8_to_linear(t[2]))
}

/// Checks every pixel at least 0.1 texel from a texel edge against `expect(u, v)`
/// (the texel a pixel centre's UV must show); returns how many were checked.
fn check_texels(name: &str, r: &common::Rendered, lo: [f64; 2], hi: [f64; 2], expect: impl Fn(f64, f64) -> usize) {
    let mut checked = 0;
    for y in 0..W {
        for x in 0..W {
            let s = [(x as f64 + 0.5) / W as f64, (y as f64 + 0.5) / W as f64];
            let (u, v) = (lo[0] + s[0] * (hi[0] - lo[0]), lo[1] + s[1] * (hi[1] - lo[1]));
            let near_edge = |t: f64| {
                let f = (2.0 * t).rem_euclid(1.0);
                !(0.1..=0.9).contains(&f)
            };
            if near_edge(u) || near_edge(v) {
                continue;
            }
            let want = linear(TEXELS[expect(u, v)]);
            let got = hdr(r, x, y);
            assert!(
                (got - want).abs().max_element() < 2e-3,
                "{name}: pixel ({x}, {y}) at uv ({u:.3}, {v:.3}) shows {got:.4?}, expected texel {} {want:.4?}",
                expect(u, v)
            );
            checked += 1;
        }
    }
    println!("{name}: {checked} pixels show their texel");
    assert!(checked > (W * W / 3) as usize, "{name}: only {checked} pixels checked");
}

/// Texel of a wrapped coordinate pair in [0, 1)².
fn texel(u: f64, v: f64) -> usize {
    let i = |t: f64| ((t * 2.0).floor() as usize).min(1);
    i(v) * 2 + i(u)
}

fn repeat(t: f64) -> f64 {
    t.rem_euclid(1.0)
}

fn clamp(t: f64) -> f64 {
    t.clamp(0.0, 0.999)
}

fn mirror(t: f64) -> f64 {
    let m = t.rem_euclid(2.0);
    if m > 1.0 {
        2.0 - m
    } else {
        m
    }
}

#[test]
fn checker_texels_land_in_their_quarters_with_repeat_clamp_and_mirror() {
    let (r, s) = render("checker 0..1", &quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT));
    assert!(s.materials[0].base_color_texture.is_some());
    // Each quarter of the image is one texel: top-left red, top-right green, bottom-left blue.
    for (x, y, t) in [(16, 16, 0), (48, 16, 1), (16, 48, 2), (48, 48, 3)] {
        assert!((hdr(&r, x, y) - linear(TEXELS[t])).abs().max_element() < 2e-3, "quarter ({x}, {y})");
    }
    check_texels("checker 0..1", &r, [0.0, 0.0], [1.0, 1.0], texel);

    let (lo, hi) = ([-0.5, -0.5], [2.5, 1.5]);
    let (r, _) = render("repeat", &quad([lo[0] as f32, lo[1] as f32], [hi[0] as f32, hi[1] as f32], GL_WRAP_REPEAT));
    check_texels("repeat", &r, lo, hi, |u, v| texel(repeat(u), repeat(v)));
    let (r, _) = render("clamp", &quad([lo[0] as f32, lo[1] as f32], [hi[0] as f32, hi[1] as f32], GL_CLAMP));
    check_texels("clamp", &r, lo, hi, |u, v| texel(clamp(u), clamp(v)));
    let (r, _) = render("mirror", &quad([lo[0] as f32, lo[1] as f32], [hi[0] as f32, hi[1] as f32], GL_MIRRORED));
    check_texels("mirror", &r, lo, hi, |u, v| texel(mirror(u), mirror(v)));
}

#[test]
fn texture_transform_and_second_coordinate_set_are_applied() {
    // KHR_texture_transform: rotation π/2 then offset (0, 1): u' = v, v' = 1 − u (the extension's matrix).
    let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    q.json["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_texture_transform"]);
    q.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
        json!({"KHR_texture_transform": {"rotation": std::f64::consts::FRAC_PI_2, "offset": [0, 1]}});
    let (r, _) = render("transform", &q);
    check_texels("transform", &r, [0.0, 0.0], [1.0, 1.0], |u, v| texel(repeat(v), repeat(1.0 - u)));

    // texCoord 1 samples TEXCOORD_1 (here flipped left-right); TEXCOORD_0 is a constant.
    let mut q = quad([0.7, 0.7], [0.7, 0.7], GL_WRAP_REPEAT);
    let uv1 = q.floats(&[[1.0f32, 0.0], [0.0, 0.0], [1.0, 1.0], [0.0, 1.0]], "VEC2");
    q.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] = json!(uv1);
    q.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(1);
    let (r, _) = render("texCoord 1", &q);
    check_texels("texCoord 1", &r, [1.0, 0.0], [0.0, 1.0], texel);
}

#[test]
fn mipmaps_average_in_linear_light_and_minified_textures_use_them() {
    // CPU: a 2×2 level of red, green, blue, grey averages to one texel in linear light.
    let (w, h, px) = downsample(2, 2, TEXELS.as_flattened());
    assert_eq!((w, h), (1, 1));
    let mean = TEXELS.iter().map(|t| linear(*t)).sum::<DVec3>() / 4.0;
    let got = linear([px[0], px[1], px[2], 255]);
    assert!((got - mean).abs().max_element() < 4e-3, "{got:?} vs {mean:?}");
    assert_eq!(mip_count(256, 64), 9);
    assert_eq!(mip_count(1, 1), 1);
    // Odd sides fold the last row/column in: a 3×1 image of 0, 0, 255 has one level-1 texel with all three.
    let (w, h, px) = downsample(3, 1, &[0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255, 255]);
    assert_eq!((w, h), (1, 1));
    assert!((srgb8_to_linear(px[0]) - 1.0 / 3.0).abs() < 4e-3);

    // GPU: a 48×48 one-texel checker of black and white on a quad of 16×16 pixels,
    // each pixel centre on a texel centre, 3 texels apart. With trilinear filtering every pixel
    // is the linear mean (0.5); without mips it aliases to 0 or 1.
    let n = 48;
    let fine: Vec<u8> =
        (0..n * n).flat_map(|i| if (i % n + i / n) % 2 == 0 { [0, 0, 0, 255] } else { [255; 4] }).collect();
    let image = data_uri("image/png", &png(n, n, &fine));
    let mut spread = Vec::new();
    for mip in [true, false] {
        let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
        q.json["images"][0]["uri"] = json!(image);
        q.json["samplers"][0] = json!({"magFilter": 9729, "minFilter": if mip { 9987 } else { GL_NEAREST }});
        let mut s = load(&q, &LoadOptions::default()).scene;
        s.ambient = DVec3::ZERO;
        let r = common::render(&s, RenderSettings::default(), 16, 16);
        common::assert_matches("minified checker", &r, 200);
        let v: Vec<f64> = r.hdr.pixels.iter().map(|p| p[0] as f64).collect();
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        println!("minified checker, mipmaps {mip}: red from {lo:.3} to {hi:.3}");
        spread.push((lo, hi));
    }
    assert!(spread[0].0 > 0.45 && spread[0].1 < 0.55, "mipmapped: {:?}", spread[0]);
    assert!(spread[1].0 < 0.05 && spread[1].1 > 0.95, "without mips the checker aliases: {:?}", spread[1]);
}

#[test]
fn vertex_colours_multiply_the_base_colour_at_each_corner() {
    // Two triangles: float VEC4 colours (with the texture) and normalized u16 VEC3 (no texture).
    let corners = [[1.0f32, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]];
    for (name, u16_colors, textured) in [("float colours", false, false), ("u16 colours on the texture", true, true)] {
        let mut q = quad([0.3, 0.3], [0.3, 0.3], GL_WRAP_REPEAT); // the red texel everywhere
        let col = if u16_colors {
            let c: Vec<Vec<f32>> = corners.iter().map(|c| c[..3].to_vec()).collect();
            q.normalized(&c, 5123, "VEC3")
        } else {
            q.floats(&corners, "VEC4")
        };
        q.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(col);
        if !textured {
            q.json["materials"][0]["pbrMetallicRoughness"] = json!({"metallicFactor": 0});
        }
        let (r, s) = render(name, &q);
        assert!(s.meshes[0].colors.is_some());
        let tex = if textured { linear(TEXELS[0]) } else { DVec3::ONE };
        // Pixels 4 px in from each corner: mostly that corner's colour.
        for (x, y, k) in [(3, 3, 0), (60, 3, 1), (3, 60, 2)] {
            let c = hdr(&r, x, y);
            let want = DVec3::from_array(std::array::from_fn(|i| corners[k][i] as f64)) * tex;
            println!("{name}: corner {k} pixel ({x}, {y}) = {c:.3?}");
            let dominant = (0..3).max_by(|&a, &b| c[a].total_cmp(&c[b])).unwrap();
            if textured {
                // Red texture × green or blue vertex colour is black: only the red corner shows.
                if k == 0 {
                    assert!(c.x > 0.8 && c.y < 0.05 && c.z < 0.05, "{name}: {c:?}");
                } else {
                    assert!(c.max_element() < 0.2, "{name}: corner {k} should be dark, got {c:?}");
                }
            } else {
                assert_eq!(dominant, k, "{name}: corner {k} shows {c:?}");
                assert!(c[k] > 0.75 && (c - want).abs().max_element() < 0.2, "{name}: {c:?} vs {want:?}");
            }
        }
        // The centre of the quad's diagonal mixes green and blue half and half (linear interpolation).
        let c = hdr(&r, 31, 32) + hdr(&r, 32, 31);
        if !textured {
            assert!((c.y - c.z).abs() < 0.1 && c.y > 0.6, "{name}: diagonal {c:?}");
        }
    }
}

/// MASK cuts below its cutoff, OPAQUE ignores alpha, and BLEND is a layer over
/// the background (tests/layers.rs has the layers' own cases): nothing of it in
/// the G-buffer, the background where alpha is 0, the opaque quad's pixel where it is 1.
#[test]
fn alpha_mask_cuts_below_the_cutoff_blend_and_opaque_do_not() {
    // Texel alphas 0, 255, 128, 64 with cutoff 0.5: the first and last quarters are cut.
    let alphas = [0u8, 255, 128, 64];
    let texels: Vec<u8> = TEXELS.iter().zip(alphas).flat_map(|(t, a)| [t[0], t[1], t[2], a]).collect();
    let image = data_uri("image/png", &png(2, 2, &texels));
    let covered = |r: &common::Rendered, x: u32, y: u32| r.gbuffer.material((y * W + x) as usize).is_some();
    let mut opaque: Option<common::Rendered> = None;
    for (mode, factor, cut) in [
        ("MASK", 1.0, [true, false, false, true]),
        // Base colour alpha 0.9 × texel alpha 128/255 = 0.45 < 0.5: the third quarter goes too.
        ("MASK", 0.9, [true, false, true, true]),
        ("OPAQUE", 1.0, [false; 4]),
        ("BLEND", 1.0, [true; 4]),
    ] {
        let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
        q.json["images"][0]["uri"] = json!(image);
        q.json["materials"][0]["alphaMode"] = json!(mode);
        q.json["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = json!([1, 1, 1, factor]);
        let loaded = load(&q, &LoadOptions::default());
        assert!(loaded.warnings.is_empty(), "{mode}: {:?}", loaded.warnings);
        let mut s = loaded.scene;
        s.ambient = DVec3::ZERO;
        let r = common::render(&s, RenderSettings::default(), W, W);
        let quarters = [(16, 16), (48, 16), (16, 48), (48, 48)];
        if mode == "BLEND" {
            let opaque = opaque.as_ref().expect("OPAQUE ran first");
            assert!(r.gbuffer.normal_material.iter().all(|n| n[3] == u32::MAX), "BLEND is not in the G-buffer");
            let (x, y) = quarters[0];
            assert_eq!(hdr(&r, x, y), s.background.as_vec3().as_dvec3(), "BLEND α 0 leaves the background");
            let (x, y) = quarters[1];
            // Within the cutoff's bound: the layer's cluster list may hold lights the opaque tile's list left out.
            let d = (hdr(&r, x, y) - hdr(opaque, x, y)).abs().max_element();
            assert!(d < 1e-4, "BLEND α 1 is the opaque quad: {:?} vs {:?}", hdr(&r, x, y), hdr(opaque, x, y));
            let (x, y) = quarters[2];
            let a = 128.0 / 255.0;
            let want = hdr(opaque, x, y) * a + s.background * (1.0 - a);
            assert!((hdr(&r, x, y) - want).abs().max_element() < 1e-5, "BLEND α ½: {:?} vs {want:?}", hdr(&r, x, y));
            continue;
        }
        common::assert_matches(mode, &r, 1);
        for (k, (x, y)) in quarters.into_iter().enumerate() {
            assert_eq!(!covered(&r, x, y), cut[k], "{mode} α {factor}: quarter {k}");
            if cut[k] {
                assert!((hdr(&r, x, y) - s.background).abs().max_element() < 1e-6);
            }
        }
        let kept = r.gbuffer.normal_material.iter().filter(|n| n[3] != u32::MAX).count();
        let want = cut.iter().filter(|c| !**c).count() * (W * W / 4) as usize;
        assert!(kept.abs_diff(want) <= 2 * W as usize, "{mode} α {factor}: {kept} pixels kept, expected ≈{want}");
        if mode == "OPAQUE" {
            opaque = Some(r);
        }
    }
}

#[test]
fn emission_is_added_after_lighting_and_dumped() {
    // The checker as emissive texture × factor (1, 0.5, 0.25) over a dark diffuse quad.
    let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    q.json["materials"][0]["emissiveFactor"] = json!([1.0, 0.5, 0.25]);
    q.json["materials"][0]["emissiveTexture"] = json!({"index": 0});
    q.json["materials"][0]["extras"]["kd"] = json!(0.1);
    let (r, s) = render("emissive", &q);
    let e = s.materials[0].emissive;
    assert_eq!(e, DVec3::new(1.0, 0.5, 0.25));
    let emission = r.gbuffer.emissive.as_ref().expect("an emission pass ran");
    for (k, (x, y)) in [(16, 16), (48, 16), (16, 48), (48, 48)].into_iter().enumerate() {
        let t = linear(TEXELS[k]);
        let want_e = e * t;
        let i = (y * W + x) as usize;
        let got_e = DVec3::new(emission[i][0] as f64, emission[i][1] as f64, emission[i][2] as f64);
        // llvmpipe's sRGB texture decode is within 0.2 % of IEC 61966-2-1 (texel 200: 0.57658 for 0.57758).
        assert!(
            (got_e - want_e).abs().max_element() < 3e-3 * want_e.max_element(),
            "quarter {k}: emission {got_e:?} vs {want_e:?}"
        );
        // Lit: K_d·c·D·(N·L) with K_d = 0.1 × the same texel, plus the emission.
        let want = t * 0.1 + want_e;
        assert!((hdr(&r, x, y) - want).abs().max_element() < 3e-3, "quarter {k}: {:?} vs {want:?}", hdr(&r, x, y));
    }
    // Emission alone (no texture): a factor; and the dump carries it per pixel.
    let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    q.json["materials"][0]["emissiveFactor"] = json!([0.0, 0.3, 0.0]);
    q.json["materials"][0]["pbrMetallicRoughness"] = json!({"metallicFactor": 0});
    let mut s = load(&q, &LoadOptions::default()).scene;
    s.ambient = DVec3::ZERO;
    s.lights.clear();
    let ctx = common::gpu();
    let mut renderer = tilelight::Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    renderer.load_scene(&s).unwrap();
    let target = tilelight::headless::Offscreen::new(&ctx.device, 16, 16, wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.render(&s, &target.target()).unwrap();
    let hdr = renderer.read_hdr().unwrap();
    assert!(hdr.pixels.iter().all(|p| (p[1] - 0.3).abs() < 1e-6 && p[0] == 0.0), "{:?}", hdr.pixels[0]);
    let gb = renderer.read_gbuffer().unwrap();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("textures-dump");
    tilelight::export::write_dump(&dir, &s, renderer.last_view_lights(), &renderer.settings, &gb, None).unwrap();
    let dumped = image::open(dir.join("emissive.exr")).unwrap().to_rgb32f();
    assert!(dumped.pixels().all(|p| (p[1] - 0.3).abs() < 1e-6));
}

#[test]
fn gpu_matches_the_f64_reference_on_textured_scenes() {
    // Linear filtering with mips, point and spot lights, Phong and Blinn-Phong, a metal (tinted K_s).
    let samples = common::samples_dir();
    // No cutoff (brute force; tiled with ε = 0): the bound is the rounding bound alone.
    let brute = RenderSettings { lighting: tilelight::LightingMode::BruteForce, ..Default::default() };
    let tiled = RenderSettings { cutoff: 0.0, specular: SpecularModel::Phong, ..Default::default() };
    for (file, settings) in [("Duck.gltf", brute), ("BoxTextured.gltf", tiled)] {
        let loaded =
            tilelight::gltf::load(samples.join(file), &LoadOptions { aspect: 16.0 / 9.0, ..Default::default() })
                .unwrap();
        let mut s = loaded.scene;
        tilelight::builtin::scatter_lights(&mut s, loaded.bounds.unwrap(), 24, 5);
        let r = common::render(&s, settings, 160, 90);
        common::assert_matches(file, &r, 400);
        // The reference shaded textured pixels: colours vary inside the material.
        let colours: std::collections::HashSet<u32> =
            r.gbuffer.position.iter().filter(|p| p[3] != 0).map(|p| p[3]).collect();
        assert!(colours.len() > 50, "{file}: only {} distinct pixel colours", colours.len());
    }
    // A metal's highlight takes the texture (BoxTextured is metallic 1): K_s varies per pixel.
    let m = Material { specular_tint: DVec3::splat(0.5), ..Material::new("m", DVec3::ZERO, DVec3::splat(0.6), 8.0) };
    let at = SurfaceMaterial::at_pixel(&m, DVec3::new(1.0, 0.5, 0.0));
    assert!((at.ks - DVec3::new(0.6, 0.35, 0.1)).length() < 1e-12);
}

#[test]
fn bad_textures_warn_or_fail_by_name_never_panic() {
    let opts = LoadOptions::default();
    // A missing image file (a relative path that is not there): a warning; the factor is used.
    let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    q.json["images"][0] = json!({"uri": "no-such-image.png"});
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("textures-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let l = load_slice(&q.embedded(), Some(&dir), "missing.gltf", &opts).unwrap();
    println!("{:?}", l.warnings);
    assert!(l.warnings.iter().any(|w| w.contains("base colour texture skipped") && w.contains("no-such-image.png")));
    assert!(l.scene.materials[0].base_color_texture.is_none() && l.scene.images.is_empty());

    // An undecodable image: a warning naming the image; the rest of the file loads.
    let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    let mut broken = png(2, 2, TEXELS.as_flattened());
    broken.truncate(30);
    q.json["images"][0] = json!({"name": "torn", "uri": data_uri("image/png", &broken)});
    let l = load(&q, &opts);
    assert!(l.warnings.iter().any(|w| w.contains("image 0 \"torn\": cannot decode")), "{:?}", l.warnings);
    q.json["images"][0] = json!({"uri": data_uri("image/png", b"GIF89a not a png")});
    let l = load(&q, &opts);
    assert!(l.warnings.iter().any(|w| w.contains("not a PNG or JPEG") || w.contains("only PNG and JPEG")));

    // A texture index out of range: a named error (the glTF's own validation).
    let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    q.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = json!(7);
    match load_slice(&q.embedded(), None, "index.gltf", &opts) {
        Err(Error::Gltf { file, message }) => {
            println!("{message}");
            assert_eq!(file, "index.gltf");
            assert!(message.contains("baseColorTexture") && message.contains("index"), "{message}");
        }
        other => panic!("expected a named error, got {:?}", other.map(|l| l.warnings)),
    }

    // An image larger than the device allows: the loader warns (and keeps the factor) ...
    let q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    let l = load(&q, &LoadOptions { max_texture_size: 1, ..Default::default() });
    assert!(l.warnings.iter().any(|w| w.contains("larger than the device's largest texture")), "{:?}", l.warnings);
    assert!(l.scene.materials[0].base_color_texture.is_none());
    // ... and a scene built by hand gets a named error from load_scene, nothing loaded.
    let ctx = common::gpu();
    let max = ctx.device.limits().max_texture_dimension_2d;
    let mut s = load(&q, &opts).scene;
    s.images[0] = Image::new("wide", max + 1, 1, vec![255; (max as usize + 1) * 4]);
    let mut r = tilelight::Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    match r.load_scene(&s) {
        Err(e @ Error::Texture(_)) => {
            let m = e.to_string();
            println!("{m}");
            assert!(m.contains("image 0 \"wide\"") && m.contains("max_texture_dimension_2d"), "{m}");
        }
        other => panic!("expected Error::Texture, got {other:?}"),
    }

    // A JPEG decodes (image's encoder writes one here).
    let mut jpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95)
        .encode(&[200u8, 40, 40].repeat(64), 8, 8, image::ExtendedColorType::Rgb8)
        .unwrap();
    let mut q = quad([0.0, 0.0], [1.0, 1.0], GL_WRAP_REPEAT);
    q.json["images"][0] = json!({"uri": data_uri("image/jpeg", &jpeg)});
    let l = load(&q, &opts);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let px = &l.scene.images[0].rgba8[..4];
    assert!(px[0].abs_diff(200) < 8 && px[1].abs_diff(40) < 8, "{px:?}");

    // Scene validation names the material and the field.
    let mut s = load(&q, &opts).scene;
    s.materials[0].base_color_texture = Some(TextureRef::new(5));
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("material 0") && e.contains("base_color_texture") && e.contains("image 5"), "{e}");
    let mut s = load(&q, &opts).scene;
    s.meshes[0].colors = Some(vec![[2.0, 0.0, 0.0, 1.0]; 4]);
    assert!(s.validate().unwrap_err().to_string().contains("colors"));
}
