//! Which kinds of channel (positions, rotations, single axes) a filter or a simplification
//! reaches.

use crate::motion::Channel;

/// A set of the six channel kinds; a joint's channels of these kinds are the ones an edit
/// reaches, the others keep their values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChannelChoice {
    /// One bit per [`Channel::ALL`] entry.
    bits: u8,
}

impl Default for ChannelChoice {
    fn default() -> Self {
        ChannelChoice::ALL
    }
}

impl ChannelChoice {
    /// Every channel.
    pub const ALL: ChannelChoice = ChannelChoice { bits: 0b11_1111 };
    /// The three positions.
    pub const POSITIONS: ChannelChoice = ChannelChoice { bits: 0b00_0111 };
    /// The three rotations.
    pub const ROTATIONS: ChannelChoice = ChannelChoice { bits: 0b11_1000 };
    /// No channel.
    pub const NONE: ChannelChoice = ChannelChoice { bits: 0 };

    fn bit(channel: Channel) -> u8 {
        let index = Channel::ALL
            .iter()
            .position(|&other| other == channel)
            .unwrap_or(0);
        1 << index
    }

    /// Whether channels of kind `channel` are chosen.
    pub fn includes(self, channel: Channel) -> bool {
        self.bits & Self::bit(channel) != 0
    }

    /// This choice with `channel` added or taken out.
    #[must_use]
    pub fn with(self, channel: Channel, included: bool) -> ChannelChoice {
        let bits = if included {
            self.bits | Self::bit(channel)
        } else {
            self.bits & !Self::bit(channel)
        };
        ChannelChoice { bits }
    }

    /// Whether no channel is chosen.
    pub fn is_empty(self) -> bool {
        self.bits == 0
    }

    /// Reads `all`, `rotations`, `positions` or a comma-separated list of channel names
    /// (`Xrotation,Yposition`, any letter case).
    pub fn parse(text: &str) -> Result<ChannelChoice, String> {
        let text = text.trim();
        match text.to_ascii_lowercase().as_str() {
            "all" => return Ok(ChannelChoice::ALL),
            "rotations" => return Ok(ChannelChoice::ROTATIONS),
            "positions" => return Ok(ChannelChoice::POSITIONS),
            _ => {}
        }
        let mut choice = ChannelChoice::NONE;
        for name in text
            .split(',')
            .map(str::trim)
            .filter(|name| !name.is_empty())
        {
            let channel = Channel::from_bvh_name(name).ok_or_else(|| {
                format!(
                    "`{name}` is not a channel: expected all, rotations, positions or names \
                     such as Xrotation,Yposition"
                )
            })?;
            choice = choice.with(channel, true);
        }
        if choice.is_empty() {
            return Err(
                "no channel named: expected all, rotations, positions or names such as \
                        Xrotation,Yposition"
                    .to_owned(),
            );
        }
        Ok(choice)
    }

    /// The choice as [`ChannelChoice::parse`] reads it: `all`, `rotations`, `positions` or the
    /// channel names.
    pub fn describe(self) -> String {
        match self {
            ChannelChoice::ALL => "all".to_owned(),
            ChannelChoice::ROTATIONS => "rotations".to_owned(),
            ChannelChoice::POSITIONS => "positions".to_owned(),
            _ => Channel::ALL
                .into_iter()
                .filter(|&channel| self.includes(channel))
                .map(Channel::bvh_name)
                .collect::<Vec<_>>()
                .join(","),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_groups_and_channel_lists_read_back_as_they_are_described() {
        assert_eq!(ChannelChoice::parse("All"), Ok(ChannelChoice::ALL));
        assert_eq!(
            ChannelChoice::parse("rotations"),
            Ok(ChannelChoice::ROTATIONS)
        );
        assert_eq!(
            ChannelChoice::parse("positions"),
            Ok(ChannelChoice::POSITIONS)
        );
        let two = ChannelChoice::parse("yrotation, Xposition").expect("two channels");
        assert!(two.includes(Channel::RotationY));
        assert!(two.includes(Channel::PositionX));
        assert!(!two.includes(Channel::RotationX));
        assert_eq!(two.describe(), "Xposition,Yrotation");
        assert_eq!(ChannelChoice::parse(&two.describe()), Ok(two));
        for group in [
            ChannelChoice::ALL,
            ChannelChoice::ROTATIONS,
            ChannelChoice::POSITIONS,
        ] {
            assert_eq!(ChannelChoice::parse(&group.describe()), Ok(group));
        }
        assert!(ChannelChoice::parse("Wrotation").is_err());
        assert!(ChannelChoice::parse(" , ").is_err());
        assert!(
            ChannelChoice::ROTATIONS.with(Channel::RotationX, false) != ChannelChoice::ROTATIONS
        );
        assert!(ChannelChoice::NONE.is_empty());
        for channel in Channel::ALL {
            assert_eq!(
                ChannelChoice::ROTATIONS.includes(channel),
                channel.is_rotation()
            );
            assert_eq!(
                ChannelChoice::POSITIONS.includes(channel),
                !channel.is_rotation()
            );
        }
    }
}
