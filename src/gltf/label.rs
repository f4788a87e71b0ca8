//! Labels for the loader's messages, and the `Result` its parts return (a message
//! that `load` turns into an [`crate::Error::Gltf`] naming the file).

/// A part's result: the error is a message naming the glTF object.
pub(super) type R<T> = std::result::Result<T, String>;

/// "mesh 3 \"Body\"", or "mesh 3" for an unnamed object.
pub(super) fn named(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(n) if !n.is_empty() => format!("{kind} {index} \"{n}\""),
        _ => format!("{kind} {index}"),
    }
}
