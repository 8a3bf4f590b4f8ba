//! Output lists: which items a record carries and in which order, and the byte lengths that
//! follow from them in each format. Knows nothing of values or IO.

use std::fmt;
use std::str::FromStr;

/// One output-list item (the numbers are the tracker's item codes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Item {
    /// 0: one space.
    Space,
    /// 1: CR LF.
    CrLf,
    /// 2: position x, y, z.
    Position,
    /// 4: azimuth, elevation, roll in degrees.
    Euler,
    /// 5: direction cosines of the receiver's x axis.
    XCosines,
    /// 6: direction cosines of the receiver's y axis.
    YCosines,
    /// 7: direction cosines of the receiver's z axis.
    ZCosines,
    /// 11: quaternion w, x, y, z.
    Quaternion,
}

impl Item {
    /// The item's code in an `O` command.
    pub fn code(self) -> u8 {
        match self {
            Item::Space => 0,
            Item::CrLf => 1,
            Item::Position => 2,
            Item::Euler => 4,
            Item::XCosines => 5,
            Item::YCosines => 6,
            Item::ZCosines => 7,
            Item::Quaternion => 11,
        }
    }

    /// The item with this code, if the codec knows it.
    pub fn from_code(code: u8) -> Option<Item> {
        Some(match code {
            0 => Item::Space,
            1 => Item::CrLf,
            2 => Item::Position,
            4 => Item::Euler,
            5 => Item::XCosines,
            6 => Item::YCosines,
            7 => Item::ZCosines,
            11 => Item::Quaternion,
            _ => return None,
        })
    }

    /// Number of numeric values the item carries.
    pub fn value_count(self) -> usize {
        match self {
            Item::Space | Item::CrLf => 0,
            Item::Quaternion => 4,
            _ => 3,
        }
    }

    /// Bytes in an ASCII record: 7-character fields, or the separator itself.
    pub fn ascii_len(self) -> usize {
        match self {
            Item::Space => 1,
            Item::CrLf => 2,
            other => 7 * other.value_count(),
        }
    }
}

/// Why a list could not be built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ListError {
    /// No item at all.
    Empty,
    /// More items than a tracker list holds.
    TooLong(usize),
    /// A code the codec does not know.
    UnknownItem(String),
}

impl fmt::Display for ListError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ListError::Empty => write!(f, "output list is empty"),
            ListError::TooLong(n) => write!(f, "output list has {n} items, at most {MAX_ITEMS}"),
            ListError::UnknownItem(s) => write!(f, "unknown output-list item {s:?}"),
        }
    }
}

impl std::error::Error for ListError {}

/// At most this many items; keeps every record length small and bounded.
pub const MAX_ITEMS: usize = 16;

/// An ordered, non-empty output list.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct OutputList(Vec<Item>);

impl OutputList {
    /// A list of 1 to [`MAX_ITEMS`] items.
    pub fn new(items: Vec<Item>) -> Result<Self, ListError> {
        if items.is_empty() {
            return Err(ListError::Empty);
        }
        if items.len() > MAX_ITEMS {
            return Err(ListError::TooLong(items.len()));
        }
        Ok(OutputList(items))
    }

    /// 2,4,1: position, Euler angles, CR LF (the assumed power-up default).
    pub fn position_euler() -> Self {
        OutputList(vec![Item::Position, Item::Euler, Item::CrLf])
    }

    /// 2,11,1: position, quaternion, CR LF.
    pub fn position_quaternion() -> Self {
        OutputList(vec![Item::Position, Item::Quaternion, Item::CrLf])
    }

    /// The items in order.
    pub fn items(&self) -> &[Item] {
        &self.0
    }

    /// Whether the list carries `item`.
    pub fn contains(&self, item: Item) -> bool {
        self.0.contains(&item)
    }

    /// Bytes of an ASCII record: header (3) plus the items.
    pub fn ascii_len(&self) -> usize {
        3 + self.0.iter().map(|i| i.ascii_len()).sum::<usize>()
    }

    /// Bytes of a binary logical record: header (3) plus two per value. Separators (items 0
    /// and 1) carry no bytes in binary: an assumption, the manual being unavailable.
    pub fn binary_logical_len(&self) -> usize {
        3 + 2 * self.0.iter().map(|i| i.value_count()).sum::<usize>()
    }

    /// Bytes of a binary record on the wire: n + ceil(n / 7).
    pub fn binary_wire_len(&self) -> usize {
        let n = self.binary_logical_len();
        n + n.div_ceil(7)
    }
}

impl Default for OutputList {
    fn default() -> Self {
        OutputList::position_euler()
    }
}

impl fmt::Display for OutputList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, item) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{}", item.code())?;
        }
        Ok(())
    }
}

impl FromStr for OutputList {
    type Err = ListError;

    /// Parses `2,11,1` (spaces around codes are allowed).
    fn from_str(s: &str) -> Result<Self, ListError> {
        let items = s
            .split(',')
            .map(|part| {
                let part = part.trim();
                part.parse::<u8>()
                    .ok()
                    .and_then(Item::from_code)
                    .ok_or_else(|| ListError::UnknownItem(part.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        OutputList::new(items)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_match_the_protocol_text() {
        assert_eq!(OutputList::position_euler().ascii_len(), 47);
        assert_eq!(OutputList::position_quaternion().ascii_len(), 54);
        let l: OutputList = "2,11".parse().unwrap();
        assert_eq!(l.binary_logical_len(), 17);
        assert_eq!(l.binary_wire_len(), 20);
    }

    #[test]
    fn parse_and_display_round_trip() {
        let l: OutputList = " 2, 11 ,1".parse().unwrap();
        assert_eq!(l.to_string(), "2,11,1");
        assert_eq!(
            "".parse::<OutputList>(),
            Err(ListError::UnknownItem(String::new()))
        );
        assert!(matches!(
            "2,3".parse::<OutputList>(),
            Err(ListError::UnknownItem(_))
        ));
    }
}
