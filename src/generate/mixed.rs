//! `mixed`: a seeded draw over every other family, each with its own parameters
//! (`--set forest.density=0.3` applies to the forests that `mixed` draws).

use super::{sub_seed, Family, ParamDef};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `mixed` has no parameters of its own.
pub const PARAMS: &[ParamDef] = &[];

/// The family drawn for `seed` (uniform over [`Family::CONCRETE`]) and the seed it is
/// generated with.
pub fn pick(seed: u64) -> (Family, u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(sub_seed(seed, 0x006d_6978_6564));
    let f = Family::CONCRETE[rng.random_range(0..Family::CONCRETE.len())];
    (f, sub_seed(seed, 0x006d_6978_6565))
}
