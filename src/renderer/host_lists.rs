//! The light lists for the host's own shaders: shaders/host_lights.wgsl at
//! the host's bind group, and that group bound to the last frame's buffers,
//! so a host's forward pass (glass, particles, decals) shades with
//! tilelight's lights, its lists and its model.

use super::Renderer;
use crate::binning::Culling;
use crate::error::{Error, Result};
use crate::shader::SpecularModel;

/// shaders/host_lights.wgsl composed for `model`, its bindings moved to the host's
/// bind group `group`; the host pastes it ahead of its own shader code.
pub fn light_lists_wgsl(group: u32, model: SpecularModel) -> String {
    let mut defines = vec!["HAS_SPOT"];
    if model.shader_model() == SpecularModel::Phong {
        defines.push("PHONG");
    }
    let text = crate::shader::compose("host_lights.wgsl", &defines).expect("host_lights.wgsl composes");
    text.replace("@group(0) @binding(", &format!("@group({group}) @binding("))
}

/// The layout of [`Renderer::light_lists_bind_group`] (fragment and compute stages).
pub(super) fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    use crate::passes::{storage_entry, uniform_entry};
    let s = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("tilelight light lists (host) layout"),
        entries: &[
            uniform_entry(0, s),
            storage_entry(1, s),
            storage_entry(2, s),
            storage_entry(3, s),
            uniform_entry(4, s),
        ],
    })
}

impl Renderer {
    /// The bind group layout a host's pipeline puts at the group it gave
    /// [`light_lists_wgsl`].
    pub fn light_lists_layout(&self) -> &wgpu::BindGroupLayout {
        &self.light_lists_layout
    }

    /// The last encoded frame's lists, lights and constants, for the host's
    /// pass recorded after it (before the next frame's `encode` rebuilds them).
    /// Made again only when the renderer replaced a buffer. An error unless the
    /// frame was tiled with cluster lists in one batch of lights: tile lists
    /// hold the lights of the opaque surfaces' depths only, and a frame in
    /// batches keeps only its last batch's lists.
    pub fn light_lists_bind_group(&mut self) -> Result<&wgpu::BindGroup> {
        let info = self.last_info.ok_or_else(|| Error::Target("light lists: nothing encoded yet".into()))?;
        if info.grid.is_none() {
            return Err(Error::Settings(
                "light lists: the last frame was not tiled (brute force, or no point and spot lights)".into(),
            ));
        }
        if info.culling != Culling::Clusters {
            return Err(Error::Settings(format!(
                "light lists: the last frame's lists are {:?} lists, valid only at its opaque surfaces' depths; \
                 set RenderSettings::culling to Culling::Clusters",
                info.culling
            )));
        }
        if info.batches > 1 {
            return Err(Error::Settings(format!(
                "light lists: the last frame ran {} batches of lights and keeps only the last one's lists \
                 (raise max_list_bytes, or fewer lights)",
                info.batches
            )));
        }
        if self.light_lists_group.is_none() {
            self.light_lists_group = Some(crate::passes::bind_group(
                &self.device,
                "tilelight light lists (host)",
                &self.light_lists_layout,
                &[
                    (0, self.frame_buf.as_entire_binding()),
                    (1, self.dir_lights.buffer.as_entire_binding()),
                    (2, self.local_lights.buffer.as_entire_binding()),
                    (3, self.tiles.fine_lists.buffer.as_entire_binding()),
                    (4, self.tiles.params.as_entire_binding()),
                ],
            ));
        }
        Ok(self.light_lists_group.as_ref().expect("made above"))
    }
}
