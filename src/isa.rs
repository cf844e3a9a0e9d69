//! The instruction sets the render loop is compiled for, one of which is chosen at run time:
//! a plain `cargo build --release` binary runs the widest this CPU has. `LOBE_ISA` (sse2,
//! avx2, avx512) or `lobe render --isa` forces one, so that tests and benchmarks can run each
//! on one machine.
//!
//! Each is the same Rust code (`render::render_tile`, with the integrator inlined into it)
//! compiled under `#[target_feature]`: wider registers and VEX/EVEX encodings, not a different
//! algorithm. The one piece written for a path is the BVH node test, eight boxes in one
//! 256-bit vector under AVX2 and AVX-512 (`accel::NodeTest`), operation for operation the
//! 128-bit one. None lets the compiler fuse a multiply and an add (Rust never contracts float
//! expressions), so every path computes the same bits: `tests/render/isa.rs` checks it.

#[cfg(target_arch = "x86_64")]
use crate::accel::Avx2;
use crate::accel::{Halves, NodeTest};
use crate::batch::Finish;
use anyhow::{Result, bail};

/// Work that `Isa::run` compiles for one instruction set, given that set's node test, which
/// also takes the wave's glossy batches out of line for it (`batch::Finish`); a generic
/// closure, which Rust's closures cannot be.
pub trait Kernel {
    type Output;
    fn run(self, wide: impl NodeTest + Finish) -> Self::Output;
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// x86-64's baseline (SSE2); on other architectures, their baseline.
    Sse2,
    /// AVX2 with FMA, BMI1/2, LZCNT and POPCNT (x86-64-v3).
    Avx2,
    /// AVX-512 F, VL, BW, DQ and CD on top of AVX2 (x86-64-v4).
    Avx512,
}

impl Isa {
    pub const ALL: [(&'static str, Isa); 3] = [("sse2", Isa::Sse2), ("avx2", Isa::Avx2), ("avx512", Isa::Avx512)];

    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(_, i)| *i == self).map(|(n, _)| *n).expect("every path is named")
    }

    /// Whether this CPU can run the path.
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            let v3 = || {
                is_x86_feature_detected!("avx2")
                    && is_x86_feature_detected!("fma")
                    && is_x86_feature_detected!("bmi1")
                    && is_x86_feature_detected!("bmi2")
                    && is_x86_feature_detected!("lzcnt")
                    && is_x86_feature_detected!("popcnt")
            };
            match self {
                Isa::Sse2 => true,
                Isa::Avx2 => v3(),
                Isa::Avx512 => {
                    v3() && is_x86_feature_detected!("avx512f")
                        && is_x86_feature_detected!("avx512vl")
                        && is_x86_feature_detected!("avx512bw")
                        && is_x86_feature_detected!("avx512dq")
                        && is_x86_feature_detected!("avx512cd")
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == Isa::Sse2
        }
    }

    /// The widest path this CPU runs.
    pub fn best() -> Isa {
        [Isa::Avx512, Isa::Avx2].into_iter().find(|i| i.available()).unwrap_or(Isa::Sse2)
    }

    /// The path `name` names, if this CPU runs it.
    pub fn named(name: &str, what: &str) -> Result<Isa> {
        let Some(&(_, isa)) = Self::ALL.iter().find(|(n, _)| *n == name) else {
            let names: Vec<&str> = Self::ALL.iter().map(|(n, _)| *n).collect();
            bail!("{what} = {name:?}: expected one of {}", names.join(", "));
        };
        isa.on_this_cpu(&format!("{what} = {name:?}"))
    }

    /// This path, if this CPU runs it; `what` names it in the error.
    pub fn on_this_cpu(self, what: &str) -> Result<Isa> {
        if !self.available() {
            bail!("{what}: this CPU does not have it (its widest is {})", Isa::best().name());
        }
        Ok(self)
    }

    /// `kernel`, compiled for this path (which the CPU must have: `available`) and handed
    /// the path's node test: it is inlined into one function per path that carries the
    /// path's target features, and so is all that it inlines. `lobe bench`'s ray batches
    /// trace through it, as a render's rays are traced. The render loop
    /// (`render::render_tile`) has the same three functions written out with its arguments:
    /// through a closure it took 2.5–3 % more instructions (callgrind, the Cornell box and
    /// the bunny).
    #[inline(always)]
    pub fn run<K: Kernel>(self, kernel: K) -> K::Output {
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
            fn avx2<K: Kernel>(kernel: K) -> K::Output {
                // SAFETY: this copy runs only where the CPU has AVX2 (below).
                kernel.run(unsafe { Avx2::new_unchecked() })
            }
            #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,avx512f,avx512vl,avx512bw,avx512dq,avx512cd")]
            fn avx512<K: Kernel>(kernel: K) -> K::Output {
                // SAFETY: as `avx2`'s; AVX-512 includes AVX2.
                kernel.run(unsafe { Avx2::new_unchecked() })
            }
            debug_assert!(self.available());
            // SAFETY: callers only pick a path that `available` found on this CPU.
            match self {
                Isa::Avx512 => return unsafe { avx512(kernel) },
                Isa::Avx2 => return unsafe { avx2(kernel) },
                Isa::Sse2 => {}
            }
        }
        kernel.run(Halves)
    }

    /// `LOBE_ISA`'s path when it is set, else the widest.
    pub fn from_env() -> Result<Isa> {
        match std::env::var("LOBE_ISA") {
            Ok(name) => Self::named(&name, "LOBE_ISA"),
            Err(_) => Ok(Isa::best()),
        }
    }
}
