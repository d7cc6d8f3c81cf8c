//! Take against take in the session: which two characters (or a character and itself as
//! loaded) are compared, the comparison of their motion as edited (in the first one's units,
//! the second scaled as the view shows it against the first), worked out again when either
//! changes, and the limb colours it gives at the current frame.
#![forbid(unsafe_code)]

use glam::Vec4;

use crate::motion::compare::{CompareSettings, Comparison, compare_clips};
use crate::session::Session;

/// What the first character is compared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompareWith {
    /// Another character on stage, by index.
    Character(usize),
    /// Itself as loaded: what its edits changed (a saved version of it is compared by adding
    /// its file as another character).
    AsLoaded,
}

/// Which takes are compared, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CompareChoice {
    /// The character whose frames and units the figures are in.
    pub a: usize,
    /// What it is compared with.
    pub b: CompareWith,
    /// Move b so that its root is on a's at frame 0.
    pub align_roots: bool,
}

/// The comparison shown, and what it was worked out from.
#[derive(Clone, Debug)]
pub struct ComparisonState {
    /// What was asked.
    pub choice: CompareChoice,
    /// The figures.
    pub result: Comparison,
    /// The characters' documents and revisions it was worked out from.
    sources: [(u64, u64); 2],
    /// What the second take's lengths were multiplied by.
    b_units_in_a: f32,
    /// How each was stood up.
    ups: [crate::scene::UpAxis; 2],
}

/// The share of a character's height at which a limb's error shows in full red.
pub const FULL_ERROR_HEIGHT_SHARE: f32 = 0.05;

/// The error scale's colours (linear RGB): green for no error, amber at half the error shown
/// in full, red from there on. The amber is orange rather than yellow, apart from the
/// selection's yellow and the IK chain's magenta.
pub const ERROR_SCALE: [Vec4; 3] = [
    Vec4::new(0.10, 0.62, 0.20, 1.0),
    Vec4::new(1.0, 0.26, 0.0, 1.0),
    Vec4::new(0.85, 0.08, 0.05, 1.0),
];

/// The colour of a limb `error` away from the other take, with `full` the error shown in
/// full red (linear RGB): along [`ERROR_SCALE`], green for none, amber at half, red from
/// `full` on.
pub fn error_color(error: f32, full: f32) -> Vec4 {
    let t = if full > 0.0 {
        (error / full).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let [green, amber, red] = ERROR_SCALE;
    if t < 0.5 {
        green.lerp(amber, t * 2.0)
    } else {
        amber.lerp(red, (t - 0.5) * 2.0)
    }
}

/// The colour of a limb whose joint the other take does not have: a mid grey.
pub const UNMATCHED_COLOR: Vec4 = Vec4::new(0.45, 0.45, 0.45, 1.0);

impl Session {
    /// The comparison shown, if any (its figures as of the last [`Session::update_poses`]);
    /// none once what it compared has left the stage or the choice has changed.
    pub fn comparison(&self) -> Option<&ComparisonState> {
        self.comparison
            .as_ref()
            .filter(|state| Some(state.choice) == self.valid_choice())
    }

    /// What is asked to be compared, if anything.
    pub fn compare_choice(&self) -> Option<CompareChoice> {
        self.compare_choice
    }

    /// The choice with its characters on stage, or `None`.
    fn valid_choice(&self) -> Option<CompareChoice> {
        let choice = self.compare_choice?;
        let count = self.characters.len();
        let b_ok = match choice.b {
            CompareWith::Character(b) => b < count && b != choice.a,
            CompareWith::AsLoaded => true,
        };
        (choice.a < count && b_ok).then_some(choice)
    }

    /// Works the comparison out again when what it compares has changed since, and no drag
    /// is making an edit.
    pub(super) fn refresh_comparison(&mut self) {
        let Some(choice) = self.valid_choice() else {
            self.comparison = None;
            return;
        };
        let a = &self.characters[choice.a];
        let b = match choice.b {
            CompareWith::Character(b) => &self.characters[b],
            CompareWith::AsLoaded => a,
        };
        let sources = [
            (a.document.id(), a.document.revision()),
            match choice.b {
                CompareWith::Character(_) => (b.document.id(), b.document.revision()),
                CompareWith::AsLoaded => (a.document.id(), u64::MAX),
            },
        ];
        // In the first take's units as the view shows the two: each at its display scale
        // (its Scale, and the common height when that is on).
        let b_units_in_a = match choice.b {
            CompareWith::Character(_) => {
                let ratio = b.display_scale / a.display_scale;
                if ratio.is_finite() && ratio > 0.0 {
                    ratio
                } else {
                    1.0
                }
            }
            CompareWith::AsLoaded => 1.0,
        };
        if let Some(state) = &self.comparison
            && state.choice == choice
            && state.sources == sources
            && state.b_units_in_a.to_bits() == b_units_in_a.to_bits()
            && state.ups == [a.up, b.up]
        {
            return;
        }
        if a.document.is_grouping() || b.document.is_grouping() {
            return;
        }
        let a_clip = a.document.baked_clip();
        // Each stood up as the view stands it.
        let settings = CompareSettings {
            align_roots: choice.align_roots,
            b_units_in_a,
            a_turn: a.up.display_from_file().rotation,
            b_turn: b.up.display_from_file().rotation,
        };
        let ups = [a.up, b.up];
        let result = match choice.b {
            CompareWith::Character(_) => {
                compare_clips(&a_clip, &b.document.baked_clip(), &settings)
            }
            CompareWith::AsLoaded => compare_clips(&a_clip, a.document.captured(), &settings),
        };
        self.comparison = Some(ComparisonState {
            choice,
            result,
            sources,
            b_units_in_a,
            ups,
        });
    }

    /// Per joint of character `index`, the colour of its limb by its error at the current
    /// time, when the character is one of the two compared; `None` otherwise.
    pub(super) fn error_colors(&self, index: usize) -> Option<Vec<Vec4>> {
        let state = self.comparison()?;
        let frame = self
            .characters
            .get(state.choice.a)?
            .frame_at(self.clock.time_secs());
        // Past the overlap there is nothing to compare with.
        if frame >= state.result.frames {
            return None;
        }
        let side_a = state.choice.a == index;
        let side_b = state.choice.b == CompareWith::Character(index);
        if !side_a && !side_b {
            return None;
        }
        let character = self.characters.get(index)?;
        let full = (self.characters[state.choice.a].height * FULL_ERROR_HEIGHT_SHARE).max(1e-6);
        let mut colors = vec![UNMATCHED_COLOR; character.document.skeleton().joints().len()];
        let errors = state
            .result
            .errors_at(frame.min(state.result.frames.saturating_sub(1)));
        for (&(joint_a, joint_b), &error) in state.result.matching.pairs.iter().zip(errors) {
            let joint = if side_a { joint_a } else { joint_b };
            if let Some(color) = colors.get_mut(joint.index()) {
                *color = error_color(error, full);
            }
        }
        Some(colors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::session::{DisplayCommand, EditingCommand, NewCharacter};

    #[test]
    fn a_character_against_itself_as_loaded_shows_what_an_edit_moved() {
        let mut session = Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.0);
        session.apply(DisplayCommand::SetComparison(Some(CompareChoice {
            a: 0,
            b: CompareWith::AsLoaded,
            align_roots: false,
        })));
        session.update_poses();
        let state = session.comparison().expect("compared");
        assert_eq!(state.result.max, 0.0);
        let frames = state.result.frames;
        // Key the left thigh at frame 40: its leg parts from the capture around there.
        let document = &session.characters()[0].document;
        let thigh = document.find_joint("LeftUpLeg").expect("a thigh");
        let channel = document.skeleton().first_channel(thigh);
        session.apply(EditingCommand::Edit {
            character: 0,
            command: crate::edit::EditCommand::SetKey {
                channel,
                frame: 40,
                value: 60.0,
                interpolation: crate::edit::Interpolation::Smooth,
            },
        });
        session.update_poses();
        let state = session.comparison().expect("compared again");
        assert_eq!(state.result.frames, frames);
        assert!(state.result.max > 0.0);
        assert!(state.result.max_per_frame[40] > 0.0);
        // The shin is coloured by its error, the head is green (no error).
        session.apply(crate::session::PlaybackCommand::SeekFrame(40));
        session.update_poses();
        let colors = session.error_colors(0).expect("coloured");
        let document = &session.characters()[0].document;
        let shin = document.find_joint("LeftLeg").expect("a shin");
        let head = document.find_joint("Head").expect("a head");
        assert_eq!(colors[head.index()], error_color(0.0, 1.0));
        assert_ne!(colors[shin.index()], error_color(0.0, 1.0));
        // The limbs drawn take those colours.
        let view = session.scene_view(1.0);
        assert!(
            view.limbs
                .iter()
                .any(|limb| limb.color == colors[shin.index()])
        );
        // Off, nothing is compared.
        session.apply(DisplayCommand::SetComparison(None));
        session.update_poses();
        assert!(session.comparison().is_none());
    }

    #[test]
    fn two_characters_compare_and_a_removed_one_ends_the_comparison() {
        let mut session = Session::new(
            vec![
                NewCharacter::without_file("a", demo_clip()),
                NewCharacter::without_file("b", demo_clip()),
            ],
            1.0,
        );
        session.apply(DisplayCommand::SetComparison(Some(CompareChoice {
            a: 0,
            b: CompareWith::Character(1),
            align_roots: true,
        })));
        session.update_poses();
        let state = session.comparison().expect("compared");
        assert_eq!(state.result.max, 0.0, "the same walk, roots aligned");
        assert!(session.error_colors(1).is_some());
        session.apply(crate::session::CharactersCommand::RemoveCharacter(1));
        assert!(
            session.comparison().is_none(),
            "gone at once, before an update"
        );
        session.update_poses();
        assert!(session.comparison().is_none());
        // A scene replaced under a comparison of its second character ends it at once.
        session.apply(crate::session::CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![NewCharacter::without_file("c", demo_clip())],
        });
        session.apply(DisplayCommand::SetComparison(Some(CompareChoice {
            a: 1,
            b: CompareWith::Character(0),
            align_roots: false,
        })));
        session.update_poses();
        assert!(session.comparison().is_some());
        session.apply(crate::session::CharactersCommand::AddCharacters {
            replace: true,
            characters: vec![NewCharacter::without_file("d", demo_clip())],
        });
        assert!(session.comparison().is_none());
        assert!(session.error_colors(0).is_none());
    }

    #[test]
    fn the_error_colour_goes_from_green_through_amber_to_red() {
        let (none, half, full) = (
            error_color(0.0, 2.0),
            error_color(1.0, 2.0),
            error_color(5.0, 2.0),
        );
        assert_eq!([none, half, full], ERROR_SCALE);
        assert!(none.y > none.x && half.x > 0.9 && full.x > full.y * 5.0);
        // The middle is orange: its hue well short of yellow's 60 degrees.
        let hue = hue_degrees(srgb(half));
        assert!((20.0..40.0).contains(&hue), "{hue}");
    }

    /// A linear colour in sRGB, 0 to 1.
    fn srgb(linear: Vec4) -> glam::Vec3 {
        let encode = |c: f32| {
            if c <= 0.003_130_8 {
                c * 12.92
            } else {
                1.055 * c.powf(1.0 / 2.4) - 0.055
            }
        };
        glam::Vec3::new(encode(linear.x), encode(linear.y), encode(linear.z))
    }

    /// The hue of an sRGB colour, in degrees (red 0, yellow 60, green 120).
    fn hue_degrees(rgb: glam::Vec3) -> f32 {
        let (high, low) = (rgb.max_element(), rgb.min_element());
        let chroma = (high - low).max(f32::MIN_POSITIVE);
        let sector = if high == rgb.x {
            ((rgb.y - rgb.z) / chroma).rem_euclid(6.0)
        } else if high == rgb.y {
            (rgb.z - rgb.x) / chroma + 2.0
        } else {
            (rgb.x - rgb.y) / chroma + 4.0
        };
        sector * 60.0
    }

    /// CIE L*a*b* of a linear colour (D65).
    fn lab(linear: Vec4) -> glam::Vec3 {
        let rgb = linear.truncate();
        let xyz = glam::Mat3::from_cols(
            glam::Vec3::new(0.4124, 0.2126, 0.0193),
            glam::Vec3::new(0.3576, 0.7152, 0.1192),
            glam::Vec3::new(0.1805, 0.0722, 0.9505),
        ) * rgb;
        let white = glam::Vec3::new(0.950_47, 1.0, 1.088_83);
        let f = |t: f32| {
            if t > 0.008_856 {
                t.cbrt()
            } else {
                7.787 * t + 16.0 / 116.0
            }
        };
        let (x, y, z) = (f(xyz.x / white.x), f(xyz.y / white.y), f(xyz.z / white.z));
        glam::Vec3::new(116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z))
    }

    #[test]
    fn the_selection_the_ik_chain_and_the_error_scale_differ_clearly_from_each_other_and_the_characters()
     {
        use crate::scene::handle::IK_CHAIN_SRGB;
        use crate::scene::view::{CHARACTER_COLORS, SELECTION_COLOR, linear_from_srgb_byte};
        let ik_chain = Vec4::new(
            linear_from_srgb_byte(IK_CHAIN_SRGB[0]),
            linear_from_srgb_byte(IK_CHAIN_SRGB[1]),
            linear_from_srgb_byte(IK_CHAIN_SRGB[2]),
            1.0,
        );
        let [no_error, half_error, full_error] = ERROR_SCALE;
        let marks = [
            ("selection", SELECTION_COLOR),
            ("IK chain", ik_chain),
            ("half error", half_error),
        ];
        let others = marks
            .iter()
            .copied()
            .chain([("no error", no_error), ("full error", full_error)]);
        let others: Vec<(String, Vec4)> = others
            .map(|(name, color)| (name.to_owned(), color))
            .chain(
                CHARACTER_COLORS
                    .iter()
                    .enumerate()
                    .map(|(index, color)| (format!("character {index}"), *color)),
            )
            .collect();
        // CIE76 distances: 2.3 is just noticeable; the yellows these replace were 4 apart.
        for (name, color) in marks {
            for (other, other_color) in &others {
                if name == other {
                    continue;
                }
                let distance = lab(color).distance(lab(*other_color));
                assert!(distance > 25.0, "{name} and {other}: {distance}");
            }
        }
    }
}
