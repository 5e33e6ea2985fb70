//! A digest of a batch's observations, rewards, costs and flags, every 500 steps: two builds
//! that print the same lines stepped the same episodes bit for bit (for changes that must not
//! move a result).
//! `cargo run --release -p searoom-sim --example obs_digest -- [envs=64] [ships=8]
//! [shield=hivo|off] [steps=3000]`; one thread, seeds `0..envs`, the examples' action pool.

mod common;

use common::{action_pool, arg, batch, shield_arg};

fn main() {
    let n: usize = arg(1, 64);
    let ships: usize = arg(2, 8);
    let mode = shield_arg(3);
    let steps: usize = arg(4, 3000);
    let (mut batch, mut obs) = batch(n, ships, mode, 1, 0, false);
    let pool = action_pool(n, 7, false);
    // FNV-1a over the observations' bits, then each outcome's, in order.
    let mut digest = 0xcbf2_9ce4_8422_2325u64;
    for k in 0..steps {
        batch.step(&pool[k % pool.len()], &mut obs).expect("step");
        for x in &obs {
            digest = fnv1a(digest, &x.to_bits().to_le_bytes());
        }
        for o in batch.outcomes().iter().flatten() {
            digest = fnv1a(digest, &o.reward.to_bits().to_le_bytes());
            digest = fnv1a(digest, &o.cost.to_bits().to_le_bytes());
            digest = fnv1a(digest, &[u8::from(o.terminated), u8::from(o.truncated)]);
        }
        if (k + 1) % 500 == 0 || k + 1 == steps {
            println!("step {} digest {digest:016x}", k + 1);
        }
    }
}

fn fnv1a(digest: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(digest, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
