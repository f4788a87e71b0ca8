//! `view --script FILE`: inputs indexed by frame number, so a run is the same
//! on a fast GPU and on llvmpipe. One command a line, `FRAME COMMAND ARGS…`,
//! frames counted from 1, `#` starts a comment:
//!
//! ```text
//! 1  key plus              # a key pressed and released (names: see `Key::from_name`)
//! 2  hold w 10             # a key held for 10 frames
//! 3  drag 120 -40          # a left-button drag of (dx, dy) pixels
//! 4  wheel 2               # wheel lines (positive: nearer)
//! 5  resize 200 120        # the window's inner size, physical pixels
//! 6  screenshot orbit      # orbit.png and orbit.json (the camera) in --shots
//! ```

use std::path::Path;

use anyhow::{bail, Context, Result};

use super::keys::Key;

#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Key(Key),
    Hold(Key, u64),
    Drag(f64, f64),
    Wheel(f64),
    Resize(u32, u32),
    Screenshot(String),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub frame: u64,
    pub command: Command,
}

pub fn parse(text: &str) -> Result<Vec<Step>> {
    let mut steps = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let at = || format!("line {}: `{line}`", n + 1);
        let words: Vec<&str> = line.split_whitespace().collect();
        let frame: u64 = words[0].parse().with_context(|| format!("{}: the frame must be a number", at()))?;
        if frame == 0 {
            bail!("{}: frames count from 1", at());
        }
        let num = |i: usize| -> Result<f64> {
            let w = words.get(i).with_context(|| format!("{}: missing argument {i}", at()))?;
            let v: f64 = w.parse().with_context(|| format!("{}: `{w}` is not a number", at()))?;
            if !v.is_finite() {
                bail!("{}: `{w}` is not finite", at());
            }
            Ok(v)
        };
        let key = |i: usize| -> Result<Key> {
            let w = words.get(i).with_context(|| format!("{}: missing the key", at()))?;
            Key::from_name(w).with_context(|| format!("{}: unknown key `{w}` (known: {})", at(), Key::names()))
        };
        let count = |v: f64, what: &str| -> Result<u32> {
            if !(1.0..=16384.0).contains(&v) || v.fract() != 0.0 {
                bail!("{}: {what} must be a whole number from 1 to 16384, got {v}", at());
            }
            Ok(v as u32)
        };
        let (command, args) = match words.get(1).copied() {
            Some("key") => (Command::Key(key(2)?), 3),
            Some("hold") => (Command::Hold(key(2)?, count(num(3)?, "the frames held")? as u64), 4),
            Some("drag") => (Command::Drag(num(2)?, num(3)?), 4),
            Some("wheel") => (Command::Wheel(num(2)?), 3),
            Some("resize") => (Command::Resize(count(num(2)?, "the width")?, count(num(3)?, "the height")?), 4),
            Some("screenshot") => {
                let name = words.get(2).with_context(|| format!("{}: missing the screenshot's name", at()))?;
                if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
                    bail!("{}: a screenshot's name is letters, digits, - and _", at());
                }
                (Command::Screenshot(name.to_string()), 3)
            }
            Some(c) => bail!("{}: unknown command `{c}` (key, hold, drag, wheel, resize, screenshot)", at()),
            None => bail!("{}: a frame without a command", at()),
        };
        if words.len() > args {
            bail!("{}: too many arguments", at());
        }
        steps.push(Step { frame, command });
    }
    steps.sort_by_key(|s| s.frame);
    Ok(steps)
}

pub fn read(path: &Path) -> Result<Vec<Step>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse(&text).with_context(|| format!("in {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_command_and_names_the_line_of_an_error() {
        let s = parse(
            "# orbit\n3 drag 10 -5\n1 key plus\n2 hold w 4 # fly\n4 wheel 1.5\n5 resize 64 32\n6 screenshot a-1\n",
        )
        .unwrap();
        assert_eq!(s[0], Step { frame: 1, command: Command::Key(Key::More) });
        assert_eq!(s[1].command, Command::Hold(Key::Forward, 4));
        assert_eq!(s[2].command, Command::Drag(10.0, -5.0));
        assert_eq!(s[5].command, Command::Screenshot("a-1".into()));
        for (bad, says) in [
            ("0 key plus", "count from 1"),
            ("1 key nope", "unknown key"),
            ("1 drag 1", "missing"),
            ("1 resize 0 5", "whole number"),
            ("1 screenshot ../x", "letters"),
            ("1 fly", "unknown command"),
            ("x key plus", "number"),
            ("1 wheel 1 2", "too many"),
        ] {
            let e = format!("{:#}", parse(bad).unwrap_err());
            assert!(e.contains(says) && e.contains("line 1"), "{bad}: {e}");
        }
    }
}
