//! What accuracy costs in time: every approximation is a switch
//! ([`crate::settings`]: specular model, viewer, shading, cutoff ε, arithmetic),
//! and `tilelight accuracy` renders each against two f64 references — the
//! exact model (Phong, per pixel, local viewer, no cutoff, f32 inputs) and
//! the switch's own model — beside its GPU time.
//!
//! The f64 reference of the per-pixel models is [`crate::reference`]; the
//! Gouraud one is [`gouraud`]. The command itself (switch table, metrics,
//! report and plot) needs the `cli` feature.

pub mod gouraud;
#[cfg(feature = "cli")]
pub mod plot;
#[cfg(feature = "cli")]
pub mod run;
