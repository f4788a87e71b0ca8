//! Mesh upload: every mesh into one vertex and one index buffer, with
//! missing or zero-length normals repaired from the faces around each vertex,
//! and a second vertex buffer with texture coordinates and vertex colours
//! that only the G-buffer pass's texture path reads (an untextured frame binds
//! the first buffer alone, as before textures existed).

use wgpu::util::DeviceExt;

use crate::gpu::types::{GpuVertex, GpuVertexExtra};
use crate::scene::Mesh;

/// Where one mesh sits in the shared buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshRange {
    pub base_vertex: i32,
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_count: u32,
}

pub struct Geometry {
    pub vertices: wgpu::Buffer,
    /// Texture coordinate sets 0 and 1 ((0, 0) where a mesh lacks one) and
    /// vertex colour (white where none), in the order of `vertices`.
    pub extras: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub ranges: Vec<MeshRange>,
}

/// The normals a mesh is drawn with: its own where they are usable, else the
/// area-weighted sum of the adjacent faces' normals, normalized. A vertex of
/// degenerate faces only keeps a zero normal; the G-buffer shader then uses
/// the face normal from screen-space derivatives.
pub fn repaired_normals(mesh: &Mesh) -> Vec<[f32; 3]> {
    let n = mesh.positions.len();
    let given = mesh.normals.as_ref();
    let usable = |i: usize| given.map(|g| glam::Vec3::from(g[i])).filter(|v| v.length_squared() > 1e-20);
    if (0..n).all(|i| usable(i).is_some()) {
        return given.cloned().unwrap_or_default();
    }
    let mut acc = vec![glam::DVec3::ZERO; n];
    for tri in mesh.indices.chunks_exact(3) {
        let p = |k: usize| glam::Vec3::from(mesh.positions[tri[k] as usize]).as_dvec3();
        let face = (p(1) - p(0)).cross(p(2) - p(0)); // length = 2 × area
        for &i in tri {
            acc[i as usize] += face;
        }
    }
    (0..n)
        .map(|i| match usable(i) {
            Some(v) => v.to_array(),
            None => {
                let a = acc[i];
                if a.length_squared() > 0.0 {
                    a.normalize().as_vec3().to_array()
                } else {
                    [0.0; 3]
                }
            }
        })
        .collect()
}

impl Geometry {
    /// Uploads meshes that passed validation.
    pub fn upload(device: &wgpu::Device, meshes: &[Mesh]) -> Self {
        let mut vertices: Vec<GpuVertex> = Vec::new();
        let mut extras: Vec<GpuVertexExtra> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut ranges = Vec::with_capacity(meshes.len());
        for mesh in meshes {
            let normals = repaired_normals(mesh);
            ranges.push(MeshRange {
                base_vertex: vertices.len() as i32,
                first_index: indices.len() as u32,
                index_count: mesh.indices.len() as u32,
                vertex_count: mesh.positions.len() as u32,
            });
            vertices.extend(mesh.positions.iter().zip(&normals).map(|(p, n)| GpuVertex { position: *p, normal: *n }));
            let uv = |set: usize, i: usize| mesh.texcoords.get(set).map_or([0.0; 2], |t| t[i]);
            extras.extend((0..mesh.positions.len()).map(|i| GpuVertexExtra {
                uv0: uv(0, i),
                uv1: uv(1, i),
                color: mesh.colors.as_ref().map_or([1.0; 4], |c| c[i]),
            }));
            indices.extend_from_slice(&mesh.indices);
        }
        // Buffers may not be empty.
        if vertices.is_empty() {
            vertices.push(GpuVertex::default());
            extras.push(GpuVertexExtra::default());
        }
        if indices.is_empty() {
            indices.push(0);
        }
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let extras = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh texture coordinates and colours"),
            contents: bytemuck::cast_slice(&extras),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        Geometry { vertices, extras, indices, ranges }
    }

    /// Whether `meshes` is what was uploaded (same count and sizes).
    pub fn matches(&self, meshes: &[Mesh]) -> bool {
        self.ranges.len() == meshes.len()
            && self
                .ranges
                .iter()
                .zip(meshes)
                .all(|(r, m)| r.vertex_count as usize == m.positions.len() && r.index_count as usize == m.indices.len())
    }
}
