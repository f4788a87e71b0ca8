//! The viewer's keys: what each does, its name in a script, the winit key it
//! is on, and the help text made from them (one table, so the three agree).

use winit::keyboard::{KeyCode, PhysicalKey};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Key {
    /// Double the point and spot lights (built-in scenes with a light count).
    More,
    /// Halve them.
    Fewer,
    /// Tiled lists ↔ every light at every pixel.
    Lighting,
    /// 8 → 16 → 32-pixel tiles.
    TileSize,
    /// depth-mask → clusters → auto → tiles.
    Culling,
    /// The lights-per-tile heatmap over the image.
    Heatmap,
    /// Orbit ↔ fly camera.
    CameraMode,
    /// Pause the sphere scene's turn.
    Pause,
    /// A screenshot (PNG and the camera's JSON) in the shots folder.
    Screenshot,
    /// The help overlay.
    Help,
    Quit,
    /// Fly camera, held: forward, back, left, right, down, up.
    Forward,
    Back,
    Left,
    Right,
    Down,
    Up,
}

/// (key, script name, winit key, what it does).
const TABLE: [(Key, &str, KeyCode, &str); 17] = [
    (Key::More, "plus", KeyCode::Equal, "=/+  double the lights"),
    (Key::Fewer, "minus", KeyCode::Minus, "-    halve the lights"),
    (Key::Lighting, "b", KeyCode::KeyB, "B    tiled / brute force"),
    (Key::TileSize, "t", KeyCode::KeyT, "T    tile size 8 / 16 / 32"),
    (Key::Culling, "c", KeyCode::KeyC, "C    culling: depth-mask, clusters, auto, tiles"),
    (Key::Heatmap, "m", KeyCode::KeyM, "M    lights-per-tile heatmap"),
    (Key::CameraMode, "tab", KeyCode::Tab, "Tab  orbit / fly camera"),
    (Key::Pause, "space", KeyCode::Space, "Space  pause the sphere's turn"),
    (Key::Screenshot, "f12", KeyCode::F12, "F12  screenshot (+ camera JSON)"),
    (Key::Help, "h", KeyCode::KeyH, "H    this help"),
    (Key::Quit, "escape", KeyCode::Escape, "Esc  quit"),
    (Key::Forward, "w", KeyCode::KeyW, "WASD  fly (held)"),
    (Key::Back, "s", KeyCode::KeyS, ""),
    (Key::Left, "a", KeyCode::KeyA, ""),
    (Key::Right, "d", KeyCode::KeyD, ""),
    (Key::Down, "q", KeyCode::KeyQ, "Q/E  fly down / up (held)"),
    (Key::Up, "e", KeyCode::KeyE, ""),
];

impl Key {
    pub fn from_name(name: &str) -> Option<Key> {
        TABLE.iter().find(|t| t.1 == name).map(|t| t.0)
    }

    pub fn names() -> String {
        TABLE.iter().map(|t| t.1).collect::<Vec<_>>().join(", ")
    }

    pub fn from_winit(key: PhysicalKey) -> Option<Key> {
        match key {
            PhysicalKey::Code(KeyCode::NumpadAdd) => Some(Key::More),
            PhysicalKey::Code(KeyCode::NumpadSubtract) => Some(Key::Fewer),
            PhysicalKey::Code(KeyCode::F1) => Some(Key::Help),
            PhysicalKey::Code(code) => TABLE.iter().find(|t| t.2 == code).map(|t| t.0),
            PhysicalKey::Unidentified(_) => None,
        }
    }

    /// Whether the key acts while held (the fly camera's) rather than once a press.
    pub fn held(self) -> bool {
        matches!(self, Key::Forward | Key::Back | Key::Left | Key::Right | Key::Down | Key::Up)
    }
}

/// The help: mouse first, then the keys.
pub fn help_lines() -> Vec<&'static str> {
    let mut lines = vec!["drag  orbit (fly: look)", "wheel  nearer / farther (fly: speed)"];
    lines.extend(TABLE.iter().map(|t| t.3).filter(|s| !s.is_empty()));
    lines
}
