//! Materials: glTF's metallic-roughness mapped to Blinn-Phong, authors' `extras`,
//! and the base colour and emissive textures (each image decoded once, on first use).

use std::path::Path;

use ::gltf as gl;
use glam::DVec3;

use super::buffers::{read_uri, view_bytes};
use super::extras::{extras_object, extras_rgb};
use super::label::{named, R};
use crate::scene::*;

/// The documented mapping of glTF's metallic-roughness to Blinn-Phong:
/// K_d = base·(1 − metallic), K_s = mix(0.04, base, metallic),
/// n = 2/α² − 2 with α = roughness², clamped to [1, 10⁴]. K_a is left to K_d.
pub fn metallic_roughness_to_blinn_phong(base: DVec3, metallic: f64, roughness: f64) -> (DVec3, DVec3, f64) {
    let m = metallic.clamp(0.0, 1.0);
    let r = roughness.clamp(0.0, 1.0);
    let kd = base * (1.0 - m);
    let ks = DVec3::splat(0.04).lerp(base, m);
    let alpha = r * r;
    // α = 0 gives 2/0 = ∞, which the clamp turns into the sharpest highlight.
    let n = (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 1e4);
    (kd, ks, n)
}

pub(super) struct ImageLoader<'a> {
    buffers: &'a [Vec<u8>],
    base: Option<&'a Path>,
    max_size: u32,
    pub(super) images: Vec<Image>,
    /// glTF image index → index in `images`, or why it cannot be used.
    pub(super) done: std::collections::HashMap<usize, std::result::Result<usize, String>>,
}

impl ImageLoader<'_> {
    fn image(&mut self, img: &gl::image::Image) -> std::result::Result<usize, String> {
        if let Some(r) = self.done.get(&img.index()) {
            return r.clone();
        }
        let r = self.decode(img);
        self.done.insert(img.index(), r.clone());
        r
    }

    fn decode(&mut self, img: &gl::image::Image) -> std::result::Result<usize, String> {
        let label = named("image", img.index(), img.name());
        let bytes: std::borrow::Cow<[u8]> = match img.source() {
            gl::image::Source::View { view, .. } => {
                view_bytes(&view, self.buffers).map_err(|m| format!("{label}: {m}"))?.into()
            }
            gl::image::Source::Uri { uri, .. } => read_uri(uri, self.base).map_err(|m| format!("{label}: {m}"))?.into(),
        };
        let format = image::guess_format(&bytes).map_err(|e| format!("{label}: not a PNG or JPEG image ({e})"))?;
        if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
            return Err(format!("{label}: {format:?} images are not read (only PNG and JPEG)"));
        }
        let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes[..]), format);
        // Refuse a huge image before allocating it.
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(self.max_size);
        limits.max_image_height = Some(self.max_size);
        reader.limits(limits);
        let decoded = reader.decode().map_err(|e| match e {
            image::ImageError::Limits(_) => {
                format!("{label}: larger than the device's largest texture ({0}×{0})", self.max_size)
            }
            e => format!("{label}: cannot decode it as {format:?}: {e}"),
        })?;
        let rgba = decoded.to_rgba8();
        let (w, h) = rgba.dimensions();
        self.images.push(Image::new(img.name().unwrap_or(""), w, h, rgba.into_raw()));
        Ok(self.images.len() - 1)
    }

    /// A material's texture, or `None` with a warning when it cannot be used.
    fn texture(
        &mut self,
        texture: gl::Texture,
        tex_coord: u32,
        transform: Option<gl::texture::TextureTransform>,
        what: &str,
        label: &str,
        warnings: &mut Vec<String>,
    ) -> Option<TextureRef> {
        let image = match self.image(&texture.source()) {
            Ok(i) => i,
            Err(why) => {
                warnings.push(format!("{label}: {what} skipped: {why}; its factor is used"));
                return None;
            }
        };
        let s = texture.sampler();
        let wrap = |w: gl::texture::WrappingMode| match w {
            gl::texture::WrappingMode::Repeat => Wrap::Repeat,
            gl::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            gl::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        };
        use gl::texture::{MagFilter as Mag, MinFilter as Min};
        let (min, mipmap) = match s.min_filter() {
            None | Some(Min::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
            Some(Min::Nearest) => (Filter::Nearest, None),
            Some(Min::Linear) => (Filter::Linear, None),
            Some(Min::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
            Some(Min::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
            Some(Min::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        };
        let sampler = Sampler {
            wrap_u: wrap(s.wrap_s()),
            wrap_v: wrap(s.wrap_t()),
            mag: if s.mag_filter() == Some(Mag::Nearest) { Filter::Nearest } else { Filter::Linear },
            min,
            mipmap,
        };
        let mut t = TextureRef { image, sampler, texcoord: tex_coord, transform: UvTransform::default() };
        if let Some(x) = transform {
            t.transform = UvTransform {
                offset: glam::DVec2::from_array(x.offset().map(|c| c as f64)),
                rotation: x.rotation() as f64,
                scale: glam::DVec2::from_array(x.scale().map(|c| c as f64)),
            };
            if let Some(set) = x.tex_coord() {
                t.texcoord = set;
            }
        }
        if t.texcoord > 1 {
            warnings.push(format!(
                "{label}: {what} skipped: it samples TEXCOORD_{} (only sets 0 and 1 are read); its factor is used",
                t.texcoord
            ));
            return None;
        }
        Some(t)
    }
}

fn map_material(m: &gl::Material, index: usize, warnings: &mut Vec<String>, images: &mut ImageLoader) -> R<Material> {
    let label = named("material", index, m.name());
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, a] = pbr.base_color_factor().map(|c| c as f64);
    let base = DVec3::new(r, g, b).max(DVec3::ZERO);
    let metallic = (pbr.metallic_factor() as f64).clamp(0.0, 1.0);
    let (kd, ks, n) = metallic_roughness_to_blinn_phong(base, metallic, pbr.roughness_factor() as f64);
    let mut mat = Material::new(m.name().unwrap_or(""), kd, ks, n);
    // A metal's highlight takes the base colour: the texture tints that part of K_s.
    mat.specular_tint = (base * metallic).min(ks);
    mat.alpha = a.clamp(0.0, 1.0);
    mat.base_color_texture = pbr.base_color_texture().and_then(|info| {
        images.texture(
            info.texture(),
            info.tex_coord(),
            info.texture_transform(),
            "base colour texture",
            &label,
            warnings,
        )
    });
    let strength = m.emissive_strength().unwrap_or(1.0) as f64;
    mat.emissive = DVec3::from_array(m.emissive_factor().map(|c| c as f64)).max(DVec3::ZERO) * strength;
    if mat.emits() {
        mat.emissive_texture = m.emissive_texture().and_then(|info| {
            images.texture(
                info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                "emissive texture",
                &label,
                warnings,
            )
        });
    }
    if let Some(x) = extras_object(m.extras(), &label)? {
        for (key, v) in &x {
            match key.as_str() {
                "ka" => mat.ambient = Some(extras_rgb(v, &label, key)?),
                "kd" => mat.diffuse = extras_rgb(v, &label, key)?,
                "ks" => {
                    mat.specular = extras_rgb(v, &label, key)?;
                    // The author's K_s is what the highlight is, texture or not.
                    mat.specular_tint = DVec3::ZERO;
                }
                "shininess" => {
                    mat.shininess = v.as_f64().ok_or_else(|| format!("{label}: extras.shininess must be a number"))?
                }
                _ => {}
            }
        }
    }
    let mut skipped = Vec::new();
    if pbr.metallic_roughness_texture().is_some() {
        skipped.push("metallic-roughness texture");
    }
    if m.normal_texture().is_some() {
        skipped.push("normal texture");
    }
    if m.occlusion_texture().is_some() {
        skipped.push("occlusion texture");
    }
    if !skipped.is_empty() {
        warnings.push(format!("{label}: skipped {}", skipped.join(", ")));
    }
    match m.alpha_mode() {
        gl::material::AlphaMode::Opaque => {}
        gl::material::AlphaMode::Mask => {
            mat.alpha_mode = AlphaMode::Mask { cutoff: m.alpha_cutoff().unwrap_or(0.5) as f64 }
        }
        gl::material::AlphaMode::Blend => mat.alpha_mode = AlphaMode::Blend,
    }
    Ok(mat)
}

/// glTF's default material (white, metallic 1, roughness 1), for primitives without one.
pub(super) fn default_material() -> Material {
    let (kd, ks, n) = metallic_roughness_to_blinn_phong(DVec3::ONE, 1.0, 1.0);
    Material::new("glTF default material", kd, ks, n)
}

impl<'a> ImageLoader<'a> {
    /// Nothing decoded yet; images come from `buffers` or from files beside `base`.
    pub(super) fn new(buffers: &'a [Vec<u8>], base: Option<&'a Path>, max_size: u32) -> Self {
        ImageLoader { buffers, base, max_size, images: Vec::new(), done: Default::default() }
    }

    /// One line per texture of the file for [`super::Contents`]: its image's size, or why it is not used.
    pub(super) fn texture_lines(&self, doc: &gl::Document) -> Vec<String> {
        doc.textures()
            .map(|t| {
                let img = t.source().index();
                let state = match self.done.get(&img) {
                    Some(Ok(i)) => format!("{}×{}", self.images[*i].width, self.images[*i].height),
                    Some(Err(_)) => "unusable, see the warnings".into(),
                    None => "not used by a base colour or emissive texture".into(),
                };
                format!("{} (image {img}: {state})", named("texture", t.index(), t.name()))
            })
            .collect()
    }
}

/// The file's materials in its order, each with a line for [`super::Contents`].
pub(super) fn load_materials(
    doc: &gl::Document,
    images: &mut ImageLoader,
    warnings: &mut Vec<String>,
    lines: &mut Vec<String>,
) -> R<Vec<Material>> {
    let mut materials = Vec::new();
    for (i, m) in doc.materials().enumerate() {
        let mat = map_material(&m, i, warnings, images)?;
        lines.push(format!(
            "{}: K_d {:.3?}, K_s {:.3?}, n {:.1}",
            named("material", i, m.name()),
            mat.diffuse.to_array(),
            mat.specular.to_array(),
            mat.shininess
        ));
        materials.push(mat);
    }
    Ok(materials)
}
