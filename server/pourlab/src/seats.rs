//! Who gets a WebSocket seat: clients with the token take the controller slots kept for them
//! (observers never take those), clients without it share `max_clients` seats with at most
//! `max_clients_per_address` from one address. Under `--no-auth` every client is without a
//! token and controls, so each anonymous seat comes with a slot. Owns the counting only; the
//! socket, its close frame and the gauges are `ws`'s.

use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::Mutex;

use crate::config::Limits;

/// What a client asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Asking {
    /// It showed the token: a controller slot of its own.
    WithToken,
    /// No token (an observer; a controller too under `--no-auth`), from this address.
    Anonymous {
        controls: bool,
        address: Option<IpAddr>,
    },
}

/// A seat taken: give it back with [`Seats::give_back`].
#[derive(Debug, PartialEq, Eq)]
pub struct Seat {
    /// The controller slot (the `holder` number of the wire format), if it controls.
    pub slot: Option<u16>,
    anonymous: Option<Option<IpAddr>>,
}

pub struct Seats {
    max_clients: usize,
    max_per_address: usize,
    taken: Mutex<Taken>,
}

struct Taken {
    slots: Vec<bool>,
    anonymous: usize,
    by_address: HashMap<IpAddr, usize>,
}

impl Seats {
    /// Slots for `max_controllers` token holders, or for every anonymous client when they all
    /// control (`--no-auth`).
    pub fn new(limits: &Limits, anonymous_control: bool) -> Seats {
        let slots = if anonymous_control {
            limits.max_clients
        } else {
            limits.max_controllers
        };
        Seats {
            max_clients: limits.max_clients,
            max_per_address: limits.max_clients_per_address,
            taken: Mutex::new(Taken {
                slots: vec![false; slots.min(usize::from(u16::MAX - 1))],
                anonymous: 0,
                by_address: HashMap::new(),
            }),
        }
    }

    /// A seat, or why there is none (the reason of the close frame).
    pub fn take(&self, asking: Asking) -> Result<Seat, String> {
        let mut taken = self.taken.lock().expect("seats poisoned");
        match asking {
            Asking::WithToken => {
                let slot = taken.take_slot().ok_or_else(|| {
                    format!("no controller slot free: all {} in use", taken.slots.len())
                })?;
                Ok(Seat {
                    slot: Some(slot),
                    anonymous: None,
                })
            }
            Asking::Anonymous { controls, address } => {
                if taken.anonymous >= self.max_clients {
                    return Err(format!(
                        "server full: {} clients without the token",
                        self.max_clients
                    ));
                }
                let from_here =
                    address.map_or(0, |a| taken.by_address.get(&a).copied().unwrap_or(0));
                if from_here >= self.max_per_address {
                    return Err(format!(
                        "too many clients from one address: {} (--max-clients-per-address)",
                        self.max_per_address
                    ));
                }
                let slot = if controls {
                    Some(taken.take_slot().ok_or("no controller slot free")?)
                } else {
                    None
                };
                taken.anonymous += 1;
                if let Some(a) = address {
                    *taken.by_address.entry(a).or_default() += 1;
                }
                Ok(Seat {
                    slot,
                    anonymous: Some(address),
                })
            }
        }
    }

    pub fn give_back(&self, seat: &Seat) {
        let mut taken = self.taken.lock().expect("seats poisoned");
        if let Some(slot) = seat.slot {
            taken.slots[usize::from(slot)] = false;
        }
        if let Some(address) = seat.anonymous {
            taken.anonymous -= 1;
            if let Some(a) = address
                && let Some(n) = taken.by_address.get_mut(&a)
            {
                *n -= 1;
                if *n == 0 {
                    taken.by_address.remove(&a);
                }
            }
        }
    }
}

impl Taken {
    fn take_slot(&mut self) -> Option<u16> {
        let free = self.slots.iter().position(|taken| !taken)?;
        self.slots[free] = true;
        Some(free as u16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(max_clients: usize, per_address: usize, controllers: usize) -> Limits {
        Limits {
            max_clients,
            max_clients_per_address: per_address,
            max_controllers: controllers,
            ..Limits::default()
        }
    }

    fn observer(a: &str) -> Asking {
        Asking::Anonymous {
            controls: false,
            address: Some(a.parse().unwrap()),
        }
    }

    #[test]
    fn observers_never_take_the_controllers_slots() {
        let seats = Seats::new(&limits(2, 10, 1), false);
        let a = seats.take(observer("10.0.0.1")).unwrap();
        seats.take(observer("10.0.0.2")).unwrap();
        assert!(
            seats
                .take(observer("10.0.0.3"))
                .unwrap_err()
                .contains("server full: 2 clients")
        );
        let controller = seats.take(Asking::WithToken).unwrap();
        assert_eq!(controller.slot, Some(0));
        assert!(seats.take(Asking::WithToken).is_err(), "one slot");
        seats.give_back(&controller);
        assert_eq!(seats.take(Asking::WithToken).unwrap().slot, Some(0));
        seats.give_back(&a);
        assert!(seats.take(observer("10.0.0.3")).is_ok());
    }

    #[test]
    fn one_address_gets_at_most_its_share() {
        let seats = Seats::new(&limits(10, 2, 1), false);
        let first = seats.take(observer("10.0.0.1")).unwrap();
        seats.take(observer("10.0.0.1")).unwrap();
        assert!(
            seats
                .take(observer("10.0.0.1"))
                .unwrap_err()
                .contains("one address")
        );
        assert!(seats.take(observer("10.0.0.2")).is_ok(), "another address");
        seats.give_back(&first);
        assert!(seats.take(observer("10.0.0.1")).is_ok());
    }

    #[test]
    fn without_auth_every_anonymous_seat_controls() {
        let seats = Seats::new(&limits(3, 3, 1), true);
        let controls = Asking::Anonymous {
            controls: true,
            address: None,
        };
        let slots: Vec<_> = (0..3).map(|_| seats.take(controls).unwrap().slot).collect();
        assert_eq!(slots, [Some(0), Some(1), Some(2)]);
        assert!(seats.take(controls).is_err());
    }
}
