//! The lights a [`Renderer`](crate::Renderer) keeps on the GPU between
//! frames, and the CPU's account of them.
//!
//! A renderer's lights are fed one of two ways:
//! - **the scene** (`scene.lights`, what [`Renderer::render`](crate::Renderer::render)
//!   and `prepare` read by default): each frame the scene's lights are
//!   compared with the ones the renderer holds, and only those that differ
//!   are validated and uploaded. The comparison reads every light (a few ms
//!   at a million); a light switched on or off, or a change of kind, moves
//!   every later point/spot light by one place, and those are uploaded again.
//! - **handles** ([`Renderer::lights_mut`](crate::Renderer::lights_mut)):
//!   [`LightSet::add`], [`update`](LightSet::update), [`set_on`](LightSet::set_on),
//!   [`remove`](LightSet::remove). Each call validates the one light (with
//!   the scene's error messages, naming the light by its slot); a frame does
//!   CPU work and uploads in proportion to the lights changed since the last,
//!   whatever the camera did.
//!
//! Either way the GPU holds every point and spot light in world space, and a
//! compute pass (shaders/light_transform.wgsl) makes the frame's view-space
//! records from them; directional lights (a few) are turned on the CPU.
//!
//! **Order, and the no-flicker rule.** Lights are shaded in the order of
//! their places in the GPU's array, and a pixel's sum is rounded in that
//! order, so the order is kept stable: with the scene, it is the scene's order;
//! with handles, it is the slot order, and a removed or switched-off light
//! leaves its slot empty (an empty slot adds exactly +0 to every pixel and is
//! never binned), so no other light moves. [`LightSet::add`] takes the lowest
//! free slot. The same lights in the same slots give a bit-identical frame:
//! removing lights and adding them again in the same order (or one light
//! alone) restores the frame bit for bit; re-added in another order, two
//! lights may swap slots and the pixels they share may change by a rounding.

pub mod gpu;
pub(crate) mod record;
mod totals;

use std::collections::BTreeSet;

use glam::{DMat3, DMat4};

use crate::error::SceneError;
use crate::scene::{Light, LightKind};
use crate::view_lights::{ViewLight, ViewLightKind, ViewLights};
use record::{Record, TransformPrecision};
pub(crate) use totals::Totals;

/// No light at this place of the GPU's array.
const EMPTY: u32 = u32::MAX;
/// What changed at a place since its last upload.
const CLEAN: u8 = 0;
const MOVED: u8 = 1;
const CHANGED: u8 = 2;

/// A light in a [`LightSet`]. Stale once the light is removed: a handle to a
/// removed light is refused even after its slot is reused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LightHandle {
    slot: u32,
    generation: u32,
}

impl LightHandle {
    /// The light's slot: its place in the shading order, the index error
    /// messages name it by, and its index in the frame's tile lists.
    pub fn slot(&self) -> u32 {
        self.slot
    }
}

/// How the places of the GPU's array are assigned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Layout {
    /// The scene's switched-on point and spot lights, in scene order, packed.
    Scene,
    /// One place per slot; empty slots stay.
    Handles,
}

/// The renderer's lights: see the module docs.
#[derive(Debug)]
pub struct LightSet {
    slots: Vec<Option<Light>>,
    generations: Vec<u32>,
    free: BTreeSet<u32>,
    layout: Layout,
    /// Per place of the GPU's array: the slot of the light there, or EMPTY.
    gpu_source: Vec<u32>,
    dirty: Vec<u32>,
    /// Per place: CLEAN, MOVED (only the position changed) or CHANGED.
    marked: Vec<u8>,
    /// Each place's record as last uploaded (valid for `cache_for`): a moved
    /// light patches its position in, the rest (radii, cone, the world
    /// record) is not worked out again. 144 bytes a place.
    cache: Vec<Record>,
    cache_for: Option<(u64, TransformPrecision)>,
    /// Every place must be uploaded (a buffer was replaced, the cutoff or precision changed).
    all_dirty: bool,
    /// Slots of switched-on directional lights, ascending.
    directional: Vec<u32>,
    totals: Totals,
    /// Slots a scene sync found changed (kept for its allocation).
    changed: Vec<u32>,
}

impl Default for LightSet {
    fn default() -> Self {
        LightSet {
            slots: Vec::new(),
            generations: Vec::new(),
            free: BTreeSet::new(),
            layout: Layout::Scene,
            gpu_source: Vec::new(),
            dirty: Vec::new(),
            marked: Vec::new(),
            cache: Vec::new(),
            cache_for: None,
            all_dirty: true,
            directional: Vec::new(),
            totals: Totals::default(),
            changed: Vec::new(),
        }
    }
}

fn is_local(l: &Light) -> bool {
    !matches!(l.kind, LightKind::Directional { .. })
}

impl LightSet {
    /// Adds a light in the lowest free slot (validated first: on an error the set is unchanged).
    pub fn add(&mut self, light: Light) -> Result<LightHandle, SceneError> {
        let slot = self.free.first().copied().unwrap_or(self.slots.len() as u32);
        light.validate(slot as usize)?;
        if !self.free.remove(&slot) {
            self.slots.push(None);
            // A slot trimmed off the end keeps its generation: its old handles stay stale.
            if self.generations.len() < self.slots.len() {
                self.generations.push(0);
            }
        }
        self.put(slot, Some(light));
        Ok(LightHandle { slot, generation: self.generations[slot as usize] })
    }

    /// Replaces a light (validated first: on an error the set is unchanged).
    pub fn update(&mut self, handle: LightHandle, light: Light) -> Result<(), SceneError> {
        self.check(handle)?;
        light.validate(handle.slot as usize)?;
        self.put(handle.slot, Some(light));
        Ok(())
    }

    /// Moves a point or spot light (the common change of a light that
    /// follows something): cheaper than [`Self::update`], which clones and
    /// recounts the whole light. A directional light has no position: refused.
    pub fn set_position(&mut self, handle: LightHandle, to: glam::DVec3) -> Result<(), SceneError> {
        self.check(handle)?;
        let slot = handle.slot as usize;
        let light = self.slots[slot].as_mut().expect("checked");
        if !is_local(light) {
            return Err(SceneError::invalid(
                &format!("light {slot}"),
                "position",
                "a directional light has no position".into(),
            ));
        }
        // The rest of the light was validated when it came in: the position is all that changes.
        light.validate_position(slot, to)?;
        if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &mut light.kind {
            *position = to;
        }
        // Only the box around the lights changes of the totals.
        self.totals.grow_bounds(to);
        if self.gpu_source.get(slot).is_some_and(|&s| s != EMPTY) {
            self.mark(handle.slot, MOVED);
            // Patched now, while at hand: the frame then copies the record as it is.
            if let (Some((_, precision)), Some(r)) = (self.cache_for, self.cache.get_mut(slot)) {
                if self.marked[slot] == MOVED {
                    record::move_to(r, to, precision);
                }
            }
        }
        Ok(())
    }

    /// Switches a light on or off (an off light keeps its slot and is validated still).
    pub fn set_on(&mut self, handle: LightHandle, on: bool) -> Result<(), SceneError> {
        self.check(handle)?;
        let mut light = self.slots[handle.slot as usize].clone().expect("checked");
        if light.on != on {
            light.on = on;
            self.put(handle.slot, Some(light));
        }
        Ok(())
    }

    /// Removes a light; its handle goes stale and its slot is free for the next [`Self::add`].
    pub fn remove(&mut self, handle: LightHandle) -> Result<Light, SceneError> {
        self.check(handle)?;
        let slot = handle.slot as usize;
        let light = self.slots[slot].clone().expect("checked");
        self.put(handle.slot, None);
        self.generations[slot] = self.generations[slot].wrapping_add(1);
        self.free.insert(handle.slot);
        // Free slots at the end leave the array: the frame binds and transforms fewer places.
        while self.slots.last().is_some_and(|s| s.is_none()) {
            let last = self.slots.len() as u32 - 1;
            self.free.remove(&last);
            self.slots.pop();
        }
        self.gpu_source.truncate(self.slots.len());
        Ok(light)
    }

    /// The light of `handle`, if it is still in the set.
    pub fn get(&self, handle: LightHandle) -> Option<&Light> {
        self.check(handle).ok()?;
        self.slots[handle.slot as usize].as_ref()
    }

    /// Lights in the set (on or off).
    pub fn len(&self) -> usize {
        self.slots.len() - self.free.len()
    }

    /// No lights.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The lights with their handles, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = (LightHandle, &Light)> + '_ {
        self.slots.iter().enumerate().filter_map(|(i, l)| {
            l.as_ref().map(|l| (LightHandle { slot: i as u32, generation: self.generations[i] }, l))
        })
    }

    /// The lights in slot order: a scene with these lights renders the frame
    /// this set renders, bit for bit (empty slots add nothing; the relative
    /// order is the same).
    pub fn scene_lights(&self) -> Vec<Light> {
        self.iter().map(|(_, l)| l.clone()).collect()
    }

    fn check(&self, h: LightHandle) -> Result<(), SceneError> {
        let i = h.slot as usize;
        if self.layout == Layout::Handles
            && i < self.slots.len()
            && self.slots[i].is_some()
            && self.generations[i] == h.generation
        {
            Ok(())
        } else {
            Err(SceneError::invalid(
                &format!("light {}", h.slot),
                "handle",
                "refers to no light of this set (it was removed, or came from another set)".into(),
            ))
        }
    }

    /// Puts `light` in `slot` (Handles layout), keeping the totals and marking the place.
    fn put(&mut self, slot: u32, light: Option<Light>) {
        let i = slot as usize;
        if let Some(old) = self.slots[i].take() {
            self.totals.account(&old, -1);
            if old.on && !is_local(&old) {
                self.directional.retain(|&s| s != slot);
            }
        }
        if let Some(new) = &light {
            self.totals.account(new, 1);
            if new.on && !is_local(new) {
                let at = self.directional.partition_point(|&s| s < slot);
                self.directional.insert(at, slot);
            }
        }
        let source = match &light {
            Some(l) if l.on && is_local(l) => slot,
            _ => EMPTY,
        };
        self.slots[i] = light;
        // A new place holds whatever an earlier light left there: it is always uploaded.
        let new_place = self.gpu_source.len() <= i;
        if new_place {
            self.gpu_source.resize(i + 1, EMPTY);
        }
        // An empty place made empty again needs no upload.
        if new_place || !(self.gpu_source[i] == EMPTY && source == EMPTY) {
            self.mark(slot, CHANGED);
        }
        self.gpu_source[i] = source;
        self.maybe_recount();
    }

    fn mark(&mut self, place: u32, what: u8) {
        mark(&mut self.dirty, &mut self.marked, place, what);
    }

    fn maybe_recount(&mut self) {
        if self.totals.ops() > 4 * self.slots.len() as u64 + 1024 {
            self.totals.recount(self.slots.iter().flatten());
        }
    }

    // ---- What the renderer uses. ----

    pub(crate) fn layout(&self) -> Layout {
        self.layout
    }

    /// Its per-light arrays' capacity (the headroom rule's measure of what it holds).
    pub(crate) fn capacity(&self) -> (usize, usize) {
        (self.slots.len().max(self.gpu_source.len()), self.slots.capacity().max(self.gpu_source.capacity()))
    }

    /// Gives back what its per-light arrays hold past their use (see `gpu::target::fit_vec`).
    pub(crate) fn fit(&mut self) {
        use crate::gpu::target::fit_vec;
        fit_vec(&mut self.slots);
        fit_vec(&mut self.generations);
        fit_vec(&mut self.gpu_source);
        fit_vec(&mut self.dirty);
        fit_vec(&mut self.marked);
        fit_vec(&mut self.cache);
        fit_vec(&mut self.directional);
        fit_vec(&mut self.changed);
    }

    /// Turns the set over to handles: a set fed by the scene is emptied first.
    pub(crate) fn use_handles(&mut self) {
        if self.layout == Layout::Scene {
            *self = LightSet { layout: Layout::Handles, ..LightSet::default() };
        }
    }

    /// Makes the set equal `lights` (Scene layout): the lights that differ
    /// from the last frame's are validated (the first error is returned and
    /// nothing changes), then taken, and the places that changed are marked.
    pub(crate) fn sync_scene(&mut self, lights: &[Light]) -> Result<(), SceneError> {
        debug_assert_eq!(self.layout, Layout::Scene);
        let mut changed = std::mem::take(&mut self.changed);
        changed.clear();
        for (i, l) in lights.iter().enumerate() {
            if self.slots.get(i).and_then(|s| s.as_ref()) != Some(l) {
                if let Err(e) = l.validate(i) {
                    self.changed = changed;
                    return Err(e);
                }
                changed.push(i as u32);
            }
        }
        let removed = self.slots.len() > lights.len();
        if changed.is_empty() && !removed {
            self.changed = changed;
            return Ok(());
        }
        for i in lights.len()..self.slots.len() {
            if let Some(old) = self.slots[i].take() {
                self.totals.account(&old, -1);
            }
        }
        self.slots.truncate(lights.len());
        self.generations.resize(lights.len(), 0);
        for &i in &changed {
            let i = i as usize;
            if i >= self.slots.len() {
                self.slots.resize(i + 1, None);
            }
            if let Some(old) = self.slots[i].take() {
                self.totals.account(&old, -1);
            }
            self.totals.account(&lights[i], 1);
            self.slots[i] = Some(lights[i].clone());
        }
        // Places: the switched-on point and spot lights in scene order.
        self.directional.clear();
        let mut place = 0usize;
        let LightSet { slots, gpu_source, directional, dirty, marked, .. } = self;
        // `changed` is ascending (found in scene order): walked beside the slots.
        let mut changed_at = changed.iter().peekable();
        for (i, l) in slots.iter().enumerate() {
            let fresh = changed_at.next_if_eq(&&(i as u32)).is_some();
            let l = l.as_ref().expect("a scene has no empty slots");
            if !l.on {
                continue;
            }
            if !is_local(l) {
                directional.push(i as u32);
                continue;
            }
            if place == gpu_source.len() {
                gpu_source.push(EMPTY);
            }
            if fresh || gpu_source[place] != i as u32 {
                gpu_source[place] = i as u32;
                mark(dirty, marked, place as u32, CHANGED);
            }
            place += 1;
        }
        self.gpu_source.truncate(place);
        self.changed = changed;
        self.maybe_recount();
        Ok(())
    }

    /// The cutoff (bits) and precision the GPU's records were last made for (None before the first frame).
    pub(crate) fn uploaded_for(&self) -> Option<(u64, TransformPrecision)> {
        self.cache_for
    }

    /// Places of the GPU's array this frame transforms (empty ones included).
    pub(crate) fn places(&self) -> u32 {
        self.gpu_source.len() as u32
    }

    pub(crate) fn totals(&self) -> &Totals {
        &self.totals
    }

    /// Whether the next drain for (`cutoff`, `precision`) uploads every place.
    fn uploads_all(&self, cutoff: f64, precision: TransformPrecision) -> bool {
        self.all_dirty || self.cache_for != Some((cutoff.to_bits(), precision))
    }

    /// Records the next [`Self::drain_records`] gives.
    pub(crate) fn pending(&self, cutoff: f64, precision: TransformPrecision) -> usize {
        let n = self.gpu_source.len();
        if self.uploads_all(cutoff, precision) {
            n
        } else {
            self.dirty.iter().filter(|&&p| (p as usize) < n).count()
        }
    }

    /// Asks for every place to be uploaded at the next frame.
    pub(crate) fn mark_all(&mut self) {
        self.all_dirty = true;
    }

    /// Calls `f` with the record of every place to upload, then forgets them.
    /// Returns how many.
    pub(crate) fn drain_records(
        &mut self,
        cutoff: f64,
        precision: TransformPrecision,
        mut f: impl FnMut(&Record),
    ) -> usize {
        let n = self.gpu_source.len();
        let all = self.uploads_all(cutoff, precision);
        let LightSet { slots, gpu_source, dirty, marked, cache, .. } = self;
        cache.resize(n, record::empty(0));
        let light_at = |place: usize| {
            let s = gpu_source[place];
            slots.get(s as usize).and_then(|l| l.as_ref()).filter(|_| s != EMPTY).map(|l| (s, l))
        };
        let build = |place: usize| match light_at(place) {
            Some((s, l)) => record::record(l, s, place as u32, cutoff, precision),
            None => record::empty(place as u32),
        };
        let mut count = 0;
        if all {
            for (p, c) in cache.iter_mut().enumerate() {
                *c = build(p);
                f(c);
            }
            count = n;
        } else {
            for &p in dirty.iter().filter(|&&p| (p as usize) < n) {
                let p = p as usize;
                // MOVED: `set_position` patched the cached record already.
                if marked.get(p).copied() != Some(MOVED) {
                    cache[p] = build(p);
                }
                f(&cache[p]);
                count += 1;
            }
        }
        for &p in dirty.iter() {
            if let Some(m) = marked.get_mut(p as usize) {
                *m = CLEAN;
            }
        }
        dirty.clear();
        self.all_dirty = false;
        self.cache_for = Some((cutoff.to_bits(), precision));
        count
    }

    /// The switched-on directional lights in view space, in slot order.
    pub(crate) fn directional_view(&self, view: &DMat4) -> impl Iterator<Item = ViewLight> + '_ {
        let rot = DMat3::from_mat4(*view);
        let view = *view;
        self.directional.iter().map(move |&s| {
            ViewLight::from_light(s as usize, self.slots[s as usize].as_ref().expect("listed"), &view, &rot)
        })
    }

    /// The frame's lights in f64 view space, `local` one per place (an empty
    /// place as a light with no intensity, `source` usize::MAX): the CPU twin
    /// of the transform, for the reference, the dump and the tests.
    pub(crate) fn view_lights(&self, view: &DMat4, out: &mut ViewLights) {
        let rot = DMat3::from_mat4(*view);
        out.directional.clear();
        out.directional.extend(self.directional_view(view));
        out.local.clear();
        out.local.extend(self.gpu_source.iter().map(|&s| match self.slots.get(s as usize).and_then(|l| l.as_ref()) {
            Some(l) if s != EMPTY => ViewLight::from_light(s as usize, l, view, &rot),
            _ => empty_view_light(),
        }));
    }

    /// Every point and spot light (on or off) with its slot, in slot order.
    pub(crate) fn positioned(&self) -> impl Iterator<Item = (usize, &Light)> + '_ {
        self.slots.iter().enumerate().filter_map(|(i, l)| l.as_ref().filter(|l| is_local(l)).map(|l| (i, l)))
    }

    /// Every light in its slot, empty slots filled with a switched-off
    /// directional light (which no check rejects and which adds nothing): a
    /// scene's lights that `Scene::validate_frame` names as this set does.
    pub(crate) fn as_scene_lights(&self) -> Vec<Light> {
        let filler = Light {
            on: false,
            ..Light::directional("", glam::DVec3::NEG_Y, glam::DVec3::ZERO, glam::DVec3::ZERO, glam::DVec3::ZERO)
        };
        self.slots.iter().map(|l| l.clone().unwrap_or_else(|| filler.clone())).collect()
    }

    /// Recounts the totals from the lights (the pixel-sum check near its limit).
    pub(crate) fn recount(&mut self) {
        self.totals.recount(self.slots.iter().flatten());
    }
}

/// Marks `place` as `what` changed (the larger change wins), listing it once.
fn mark(dirty: &mut Vec<u32>, marked: &mut Vec<u8>, place: u32, what: u8) {
    let i = place as usize;
    if marked.len() <= i {
        marked.resize(i + 1, CLEAN);
    }
    if marked[i] == CLEAN {
        dirty.push(place);
    }
    marked[i] = marked[i].max(what);
}

/// An empty place in f64 view space: a point light with no intensity.
pub(crate) fn empty_view_light() -> ViewLight {
    ViewLight {
        kind: ViewLightKind::Point,
        source: usize::MAX,
        position: glam::DVec3::ZERO,
        to_light: glam::DVec3::ZERO,
        ambient: glam::DVec3::ZERO,
        diffuse: glam::DVec3::ZERO,
        specular: glam::DVec3::ZERO,
        attenuation: crate::scene::Attenuation { c0: 1.0, c1: 0.0, c2: 0.0 },
        range: None,
        cos_inner: 0.0,
        cos_outer: 0.0,
    }
}
