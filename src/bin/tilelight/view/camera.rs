//! The viewer's two cameras, over the scene's own: an orbit camera (drag turns
//! it about its target, the wheel moves it nearer or farther) and a fly camera
//! (WASD moves, Q/E down and up, a drag looks around). Both keep the scene's up
//! and projection; switching keeps the eye and the view direction.

use glam::DVec3;

use tilelight::scene::Camera;

/// Radians a pixel of drag turns.
const TURN_PER_PIXEL: f64 = 0.005;
/// Pitch stays this far from straight up or down (the look-at's up would be along the view).
const PITCH_LIMIT: f64 = 1.55;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Orbit,
    Fly,
}

/// Held movement keys of the fly camera: +1 / −1 / 0 along forward, right and up.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub forward: f64,
    pub right: f64,
    pub up: f64,
}

#[derive(Clone, Debug)]
pub struct Controls {
    pub mode: Mode,
    /// The scene's camera: its up and projection are kept.
    base: Camera,
    /// Orbit: the point turned about, and the eye's distance from it.
    target: DVec3,
    distance: f64,
    /// Fly: the eye.
    eye: DVec3,
    /// The view direction as yaw about up and pitch above the horizon.
    yaw: f64,
    pitch: f64,
    /// Units a second the fly camera moves (half the first orbit distance, at least 0.5).
    pub speed: f64,
    /// An orthonormal frame with `up` = the scene's up: the yaw is measured from `ahead` towards `side`.
    up: DVec3,
    ahead: DVec3,
    side: DVec3,
}

impl Controls {
    pub fn new(camera: &Camera) -> Controls {
        let up = camera.up.normalize();
        let dir = (camera.target - camera.eye).normalize();
        // The horizon's reference direction: the view's, or any one across up when looking straight along it.
        let flat = dir - up * dir.dot(up);
        let ahead = if flat.length() > 1e-6 { flat.normalize() } else { up.any_orthonormal_vector() };
        let side = ahead.cross(up);
        let distance = (camera.target - camera.eye).length();
        let mut c = Controls {
            mode: Mode::Orbit,
            base: *camera,
            target: camera.target,
            distance,
            eye: camera.eye,
            yaw: 0.0,
            pitch: 0.0,
            speed: (distance * 0.5).max(0.5),
            up,
            ahead,
            side,
        };
        c.set_direction(dir);
        c
    }

    fn direction(&self) -> DVec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        (self.ahead * cy + self.side * sy) * cp + self.up * sp
    }

    fn set_direction(&mut self, dir: DVec3) {
        self.pitch = dir.dot(self.up).clamp(-1.0, 1.0).asin().clamp(-PITCH_LIMIT, PITCH_LIMIT);
        self.yaw = dir.dot(self.side).atan2(dir.dot(self.ahead));
    }

    /// The camera to render: the scene's with this eye and target.
    pub fn camera(&self) -> Camera {
        let dir = self.direction();
        let (eye, target) = match self.mode {
            Mode::Orbit => (self.target - dir * self.distance, self.target),
            Mode::Fly => (self.eye, self.eye + dir * self.distance.max(1e-3)),
        };
        Camera { eye, target, up: self.up, view: None, ..self.base }
    }

    /// Follows an external camera (the sphere scene's turn): the next drag starts from it.
    pub fn follow(&mut self, camera: &Camera) {
        let mode = self.mode;
        let speed = self.speed;
        *self = Controls::new(camera);
        self.mode = mode;
        self.speed = speed;
    }

    /// Switches orbit ↔ fly, keeping the eye and the view.
    pub fn toggle_mode(&mut self) {
        let c = self.camera();
        match self.mode {
            Mode::Orbit => {
                self.eye = c.eye;
                self.mode = Mode::Fly;
            }
            Mode::Fly => {
                self.target = c.eye + self.direction() * self.distance;
                self.mode = Mode::Orbit;
            }
        }
    }

    /// A drag of (dx, dy) pixels: turns the orbit about its target, or the fly camera's view.
    pub fn drag(&mut self, dx: f64, dy: f64) {
        let sign = if self.mode == Mode::Orbit { 1.0 } else { -1.0 };
        self.yaw += sign * dx * TURN_PER_PIXEL;
        self.pitch = (self.pitch + sign * dy * TURN_PER_PIXEL).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Wheel lines: nearer (positive) or farther in orbit; faster or slower flight.
    pub fn wheel(&mut self, lines: f64) {
        let f = 0.9f64.powf(lines);
        match self.mode {
            Mode::Orbit => self.distance = (self.distance * f).max(1e-3),
            Mode::Fly => self.speed = (self.speed / f).clamp(1e-3, 1e6),
        }
    }

    /// Moves the fly camera for `dt` seconds of held keys (the orbit camera ignores them).
    pub fn fly(&mut self, m: Motion, dt: f64) {
        if self.mode != Mode::Fly || m == Motion::default() {
            return;
        }
        let dir = self.direction();
        let right = dir.cross(self.up).normalize_or_zero();
        self.eye += (dir * m.forward + right * m.right + self.up * m.up) * self.speed * dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tilelight::scene::Projection;

    fn cam() -> Camera {
        Camera::look_at(
            DVec3::new(0.0, 2.0, 6.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::Y,
            Projection::Perspective { fovy: 0.8, near: 0.1, far: 100.0 },
        )
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-9
    }

    #[test]
    fn starts_at_the_scene_camera_and_orbits_about_its_target() {
        let mut c = Controls::new(&cam());
        assert!(close(c.camera().eye, cam().eye) && close(c.camera().target, cam().target));
        let d0 = (c.camera().eye - cam().target).length();
        c.drag(200.0, 50.0);
        let e = c.camera();
        assert!(close(e.target, cam().target));
        assert!(((e.eye - e.target).length() - d0).abs() < 1e-9, "the orbit keeps its distance");
        assert!(!close(e.eye, cam().eye));
        c.wheel(2.0);
        assert!(((c.camera().eye - e.target).length() - d0 * 0.81).abs() < 1e-9);
        // Dragging far up stops short of the pole.
        c.drag(0.0, 1e5);
        assert!(c.camera().validate().is_ok());
    }

    #[test]
    fn flies_along_the_view_and_switches_back_without_a_jump() {
        let mut c = Controls::new(&cam());
        c.toggle_mode();
        let before = c.camera();
        assert!(close(before.eye, cam().eye) && close(before.target, cam().target));
        c.fly(Motion { forward: 1.0, ..Default::default() }, 1.0);
        let moved = c.camera().eye - before.eye;
        let dir = (cam().target - cam().eye).normalize();
        assert!((moved.normalize() - dir).length() < 1e-9 && (moved.length() - c.speed).abs() < 1e-9);
        let flown = c.camera();
        c.toggle_mode();
        assert!(close(c.camera().eye, flown.eye));
        assert!((c.camera().target - c.camera().eye).normalize().dot(dir) > 1.0 - 1e-9);
    }
}
