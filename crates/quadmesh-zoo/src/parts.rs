//! Creature classes and the body parts their faces are labelled with.

use std::fmt;

/// A body part: the segmentation label of a face or edge.
///
/// The label written to `.eseg` / `.fseg` files is [`Part::id`]; the names
/// are listed, in id order, in `parts.txt` next to the dataset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Part {
    /// Torso (the cephalothorax for spiders).
    Body,
    /// Head, with snout, beak, ears, horns and fangs.
    Head,
    /// Neck.
    Neck,
    /// Legs (every segment, feet included).
    Leg,
    /// Arms (front limbs of bipeds).
    Arm,
    /// Tail (the tail fan of birds, the tapering end of snakes).
    Tail,
    /// Wings.
    Wing,
    /// The spider's abdomen.
    Abdomen,
}

impl Part {
    /// Every part, in id order.
    pub const ALL: [Part; 8] = [
        Part::Body,
        Part::Head,
        Part::Neck,
        Part::Leg,
        Part::Arm,
        Part::Tail,
        Part::Wing,
        Part::Abdomen,
    ];

    /// The label written to segmentation files (the index in [`Part::ALL`]).
    pub fn id(self) -> u8 {
        self as u8
    }

    /// The part with this label, if any.
    pub fn from_id(id: u8) -> Option<Part> {
        Part::ALL.get(id as usize).copied()
    }

    /// Lower-case name as written in `parts.txt`.
    pub fn name(self) -> &'static str {
        match self {
            Part::Body => "body",
            Part::Head => "head",
            Part::Neck => "neck",
            Part::Leg => "leg",
            Part::Arm => "arm",
            Part::Tail => "tail",
            Part::Wing => "wing",
            Part::Abdomen => "abdomen",
        }
    }
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A creature class of the dataset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Class {
    /// Four-legged mammal: body, neck, head, four legs, tail.
    Quadruped,
    /// Spider: cephalothorax, abdomen, small head, eight jointed legs.
    Spider,
    /// Dinosaur-like biped: tilted body, two strong legs, small arms, long
    /// neck and head, heavy tail.
    Biped,
    /// Bird: body, neck, head with beak, two wings, two thin legs, tail fan.
    Bird,
    /// Snake: a long sinuous tapering body with a head.
    Snake,
}

impl Class {
    /// Every class, in label order.
    pub const ALL: [Class; 5] = [
        Class::Quadruped,
        Class::Spider,
        Class::Biped,
        Class::Bird,
        Class::Snake,
    ];

    /// The class label (the index in [`Class::ALL`]).
    pub fn id(self) -> u8 {
        self as u8
    }

    /// Lower-case name, used for folder and file names.
    pub fn name(self) -> &'static str {
        match self {
            Class::Quadruped => "quadruped",
            Class::Spider => "spider",
            Class::Biped => "biped",
            Class::Bird => "bird",
            Class::Snake => "snake",
        }
    }

    /// The class with this name, if any.
    pub fn from_name(name: &str) -> Option<Class> {
        Class::ALL.iter().copied().find(|c| c.name() == name)
    }

    /// The parts an instance of this class is made of.
    pub fn parts(self) -> &'static [Part] {
        match self {
            Class::Quadruped => &[Part::Body, Part::Head, Part::Neck, Part::Leg, Part::Tail],
            Class::Spider => &[Part::Body, Part::Head, Part::Leg, Part::Abdomen],
            Class::Biped => &[
                Part::Body,
                Part::Head,
                Part::Neck,
                Part::Leg,
                Part::Arm,
                Part::Tail,
            ],
            Class::Bird => &[
                Part::Body,
                Part::Head,
                Part::Neck,
                Part::Leg,
                Part::Tail,
                Part::Wing,
            ],
            Class::Snake => &[Part::Body, Part::Head, Part::Tail],
        }
    }
}

impl fmt::Display for Class {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip() {
        for (i, p) in Part::ALL.iter().enumerate() {
            assert_eq!(p.id() as usize, i);
            assert_eq!(Part::from_id(p.id()), Some(*p));
        }
        assert_eq!(Part::from_id(Part::ALL.len() as u8), None);
        for (i, c) in Class::ALL.iter().enumerate() {
            assert_eq!(c.id() as usize, i);
            assert_eq!(Class::from_name(c.name()), Some(*c));
        }
        assert_eq!(Class::from_name("unicorn"), None);
    }
}
