//! Errors for users of the library; bugs panic, bad input never does.

/// A scene that cannot be rendered: names the object and the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{object}: field `{field}`: {reason}")]
pub struct SceneError {
    /// The object, e.g. `light 3 "key"`, `material 0 "floor"`, `camera`.
    pub object: String,
    /// The field that is wrong, e.g. `inner`, `diffuse`.
    pub field: &'static str,
    /// What is wrong with it and, where there is one, the allowed range.
    pub reason: String,
}

impl SceneError {
    /// The error for `object`'s `field`.
    pub fn invalid(object: &str, field: &'static str, reason: String) -> Self {
        SceneError { object: object.to_string(), field, reason }
    }
}

/// Everything the library can fail with.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The scene failed validation; nothing was rendered.
    #[error("invalid scene: {0}")]
    Scene(#[from] SceneError),
    /// No GPU adapter matched; the message says how to get a software driver.
    #[error("{0}")]
    NoAdapter(String),
    /// The adapter could not give a device with what tilelight needs.
    #[error("could not create a device: {0}")]
    RequestDevice(String),
    /// The host's device lacks a feature or limit tilelight requires.
    #[error("the device is missing what tilelight requires: {0}")]
    Unsupported(String),
    /// wgpu reported a validation or out-of-memory error inside a tilelight call.
    #[error("GPU error in {context}: {message}")]
    Gpu {
        /// The tilelight call (or pass) it happened in.
        context: &'static str,
        /// wgpu's message.
        message: String,
    },
    /// A WGSL shader failed to compose (missing include, unbalanced #if).
    #[error("shader {file}: {message}")]
    Shader {
        /// The file under `shaders/`.
        file: String,
        /// The line and what is wrong.
        message: String,
    },
    /// Reading back from the GPU failed.
    #[error("GPU readback failed: {0}")]
    Readback(String),
    /// The target passed by the host is not usable (size, format).
    #[error("invalid render target: {0}")]
    Target(String),
    /// Writing an output file failed.
    #[error("writing {path}: {message}")]
    Output {
        /// The file that could not be written.
        path: String,
        /// The I/O or encoder error.
        message: String,
    },
    /// A render setting is out of range (tile size, cutoff, exposure).
    #[error("invalid render setting {0}")]
    Settings(String),
    /// A glTF file could not be read or converted; names the file and the object in it.
    #[error("{file}: {message}")]
    Gltf {
        /// The file as named by the caller.
        file: String,
        /// The object in it and what is wrong.
        message: String,
    },
    /// An image cannot be uploaded (larger than the device allows); names the image.
    #[error("texture: {0}")]
    Texture(String),
    /// The device was lost (destroyed, or the driver reset it): every later
    /// call fails so; make a new `Renderer` on a new device.
    #[error("the GPU device was lost ({reason}); {call} did nothing: create a new device and Renderer")]
    DeviceLost {
        /// The call that found the device lost.
        call: &'static str,
        /// wgpu's reason and message.
        reason: String,
    },
    /// A frame needed more GPU memory than `RenderSettings::memory_budget`
    /// allows (the named resource was not made; a smaller frame renders as before).
    #[error(
        "GPU memory budget: {resource} needs {bytes} bytes, but the renderer holds {held} of its {budget}-byte budget \
         (RenderSettings::memory_budget)"
    )]
    OutOfMemory {
        /// What would have grown (a buffer's or texture's label).
        resource: String,
        /// Its new size.
        bytes: u64,
        /// Bytes the renderer held.
        held: u64,
        /// The budget.
        budget: u64,
    },
    /// `render` was called before `load_scene`, or with other meshes than were loaded.
    #[error("scene geometry is not loaded: {0}")]
    GeometryNotLoaded(String),
}

/// Every fallible tilelight call returns this.
pub type Result<T, E = Error> = std::result::Result<T, E>;
