//! Where the characters stand on stage, display only: each one's scale (and the common
//! height), in place, the step that puts a new character beside the others, and what the
//! floor is laid out by. Nothing here changes what is saved.
#![forbid(unsafe_code)]

use crate::scene::{Bounds, Stage};
use crate::session::{CharacterState, Session};

/// Heights (as read) that differ by more than this factor turn the common height on, unless
/// the user chose otherwise.
pub const COMMON_HEIGHT_RATIO: f32 = 3.0;

/// The gap a character added beside the others leaves, as a fraction of its own width.
pub const BESIDE_GAP_FRACTION: f32 = 0.25;

/// The width a character counts as having when its bounds have none (a lone marker), as a
/// fraction of its height.
const NARROW_WIDTH_FRACTION: f32 = 0.3;

impl Session {
    /// Whether every character is shown as tall as the first one as read (each then times its
    /// own Scale): as the user chose, else when [`Session::heights_differ`].
    pub fn common_height(&self) -> bool {
        self.common_height_choice
            .unwrap_or_else(|| self.heights_differ())
    }

    /// Whether the characters' heights as read differ by more than [`COMMON_HEIGHT_RATIO`].
    pub fn heights_differ(&self) -> bool {
        let heights = self.characters.iter().map(|character| character.height);
        let lowest = heights.clone().fold(f32::INFINITY, f32::min);
        let highest = heights.fold(0.0f32, f32::max);
        lowest > 0.0 && highest > lowest * COMMON_HEIGHT_RATIO
    }

    /// Whether each root's travel across the floor is hidden (display only).
    pub fn in_place(&self) -> bool {
        self.in_place
    }

    /// Hands each character the scale it is shown at and whether it is shown in place: its
    /// Scale, times (with the common height on) the first character's height over its own.
    /// O(characters).
    pub(super) fn refresh_placement(&mut self) {
        let common = self.common_height();
        let reference = self.characters.first().map_or(1.0, |first| first.height);
        let in_place = self.in_place;
        for character in &mut self.characters {
            let to_common = if common && character.height > 0.0 {
                reference / character.height
            } else {
                1.0
            };
            character.display_scale = crate::scene::sane_display_scale(character.scale * to_common);
            character.in_place = in_place;
        }
    }

    /// Moves the last character on stage to the right of the others: its side offset puts
    /// its left edge a gap of [`BESIDE_GAP_FRACTION`] of its width past their right edge.
    pub(super) fn place_beside_the_others(&mut self) {
        self.refresh_placement();
        let Some((new, others)) = self.characters.split_last_mut() else {
            return;
        };
        let others = others
            .iter()
            .map(CharacterState::bounds)
            .fold(Bounds::empty(), Bounds::union);
        let own = new.bounds_without_offset();
        if others.is_empty() || own.is_empty() {
            return;
        }
        let width = own.size().x.max(new.shown_height() * NARROW_WIDTH_FRACTION);
        let offset = others.max.x - own.min.x + width * BESIDE_GAP_FRACTION;
        if offset.is_finite() {
            new.side_offset = offset;
        }
    }

    /// Fits what is shown in view from the current direction (F).
    pub(super) fn frame_all(&mut self) {
        let bounds = self.bounds();
        self.camera.frame(&bounds);
    }

    /// What the floor is laid out by: every character's bounds and the tallest as shown,
    /// hidden ones included, so that hiding one changes neither the checker nor the horizon;
    /// the floor at y = 0, where each character's vertical offset stands its ground.
    pub fn stage(&self) -> Stage {
        Stage {
            bounds: self
                .characters
                .iter()
                .map(CharacterState::bounds)
                .fold(Bounds::empty(), Bounds::union),
            character_height: self
                .characters
                .iter()
                .map(CharacterState::shown_height)
                .fold(0.0f32, f32::max),
            floor_height: 0.0,
        }
    }
}
