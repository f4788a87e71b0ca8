//! Exposure, tonemapping and the sRGB curve on the CPU. Mirror of
//! shaders/output.wgsl, used by tests and by anyone recomputing a PNG from a dump.

/// How HDR values become displayable ones (after exposure).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[repr(u32)]
pub enum Tonemap {
    /// clamp(c, 0, 1).
    Clamp = 0,
    /// c / (1 + c) per channel.
    Reinhard = 1,
    /// Narkowicz's fit of the ACES filmic curve, per channel (the default).
    #[default]
    Aces = 2,
}

impl Tonemap {
    /// The name the CLI and the dump use.
    pub fn name(self) -> &'static str {
        match self {
            Tonemap::Clamp => "clamp",
            Tonemap::Reinhard => "reinhard",
            Tonemap::Aces => "aces",
        }
    }

    /// The curve named `s` (`none` is `clamp`).
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "clamp" | "none" => Some(Tonemap::Clamp),
            "reinhard" => Some(Tonemap::Reinhard),
            "aces" => Some(Tonemap::Aces),
            _ => None,
        }
    }

    /// One channel, exposure already applied.
    pub fn apply(self, c: f64) -> f64 {
        let c = c.clamp(0.0, 1e18);
        match self {
            Tonemap::Clamp => c.clamp(0.0, 1.0),
            Tonemap::Reinhard => c / (1.0 + c),
            Tonemap::Aces => ((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)).clamp(0.0, 1.0),
        }
    }
}

/// The sRGB transfer function (linear → encoded), one channel in [0, 1].
pub fn srgb_encode(c: f64) -> f64 {
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear HDR → 8-bit sRGB, as the output pass computes it.
pub fn to_srgb8(c: f64, exposure_ev: f64, tonemap: Tonemap) -> u8 {
    let t = tonemap.apply(c * exposure_ev.exp2());
    (srgb_encode(t) * 255.0).round().clamp(0.0, 255.0) as u8
}
