//! The platform layer of gairl's firmware examples: semihosting output and exit, the
//! panic handler, the FPU mode check and stack painting. The binaries (`src/main.rs`, the
//! golden runner, and `src/bin/step.rs`, the footprint probe) hold no target-specific code.
//!
//! Nothing here formats with `core::fmt`: numbers are printed by [`Out::u32`], so a size
//! build carries no formatting machinery (about 1.4 KB on Cortex-M).
//!
//! Safety: the crate denies `unsafe` except in [`stack`], which paints and scans the
//! unused RAM between the end of the statics and the stack pointer (raw volatile accesses
//! to memory no Rust object owns); it is only called by the `step` probe.
#![no_std]
#![deny(unsafe_code)]

#[cfg(target_arch = "arm")]
use cortex_m_semihosting as sh;
#[cfg(target_arch = "riscv32")]
use riscv_semihosting as sh;

/// A model file embedded in flash with its weights word-aligned: `aligned_model!("path")`
/// is a `&'static [u8]` of the file, placed after
/// [`gairl_runtime::placement::aligning_pad`] bytes of padding at a 4-byte boundary, so
/// that the kernel reads its (larger) weights field with aligned loads. The bits are
/// those of any other placement. The path is any `include_bytes!` argument (a literal, or
/// e.g. `concat!(env!("OUT_DIR"), "/file")`).
#[macro_export]
macro_rules! aligned_model {
    ($path:expr) => {{
        const FILE: &[u8] = include_bytes!($path);
        const PAD: usize = gairl_runtime::placement::aligning_pad(FILE);
        #[repr(C, align(4))]
        struct Placed([u8; PAD], [u8; FILE.len()]);
        static PLACED: Placed = Placed([0; PAD], *include_bytes!($path));
        &PLACED.1
    }};
}

/// The target triple this was built for.
pub const TARGET: &str = env!("FW_TARGET");

/// The semihosting console (the host's stdout).
pub struct Out {
    stream: Option<sh::hio::HostStream>,
}

impl Out {
    /// Opens the host's stdout; output is dropped if the debugger refuses.
    pub fn new() -> Out {
        Out {
            stream: sh::hio::hstdout().ok(),
        }
    }

    /// Writes bytes.
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.bytes(s.as_bytes())
    }

    /// Writes `v` in decimal (most significant digit first, one write per digit: the
    /// smallest code).
    pub fn u32(&mut self, v: u32) -> &mut Self {
        if v >= 10 {
            self.u32(v / 10);
        }
        self.bytes(&[b'0' + (v % 10) as u8])
    }

    /// Writes `v` as `0x` and 8 hexadecimal digits.
    pub fn hex(&mut self, v: u32) -> &mut Self {
        const DIGITS: &[u8; 16] = b"0123456789abcdef";
        let mut buf = *b"0x00000000";
        let mut v = v;
        for b in buf.iter_mut().rev().take(8) {
            *b = DIGITS[(v & 0xf) as usize];
            v >>= 4;
        }
        self.bytes(&buf)
    }

    fn bytes(&mut self, b: &[u8]) -> &mut Self {
        if let Some(h) = self.stream.as_mut() {
            let _ = h.write_all(b);
        }
        self
    }
}

impl Default for Out {
    fn default() -> Self {
        Out::new()
    }
}

/// Ends the emulation: QEMU exits with status 0 when `ok`, 1 otherwise.
pub fn exit(ok: bool) -> ! {
    sh::debug::exit(if ok {
        sh::debug::EXIT_SUCCESS
    } else {
        sh::debug::EXIT_FAILURE
    });
    // Without a debugger attached the call returns: stay here.
    #[allow(clippy::empty_loop)]
    loop {}
}

/// No formatting: the message would pull `core::fmt` into every binary.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    Out::new().str("panic\n");
    exit(false)
}

/// The floating-point modes that break bit-exactness: flush-to-zero (subnormals read and
/// written as zero) and default-NaN. `None` on targets without an FPU (soft float, whose
/// routines always handle subnormals and NaNs in full).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FpuModes {
    /// FPSCR.FZ (bit 24).
    pub flush_to_zero: bool,
    /// FPSCR.DN (bit 25).
    pub default_nan: bool,
}

/// Reads FPSCR on a hard-float Cortex-M (`cortex-m-rt` has enabled the FPU before `main`).
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
pub fn fpu_modes() -> Option<FpuModes> {
    let r = cortex_m::register::fpscr::read();
    Some(FpuModes {
        flush_to_zero: r.fz(),
        default_nan: r.dn(),
    })
}

/// Soft float (or a RISC-V target without F): nothing to check.
#[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
pub fn fpu_modes() -> Option<FpuModes> {
    None
}

/// Prints the FPU check; `false` if flush-to-zero or default-NaN is on (vendor start-up
/// code sometimes sets them; the results would then differ from the trainer's on
/// subnormals).
pub fn check_fpu(out: &mut Out) -> bool {
    match fpu_modes() {
        None => {
            out.str("fpu: none (soft float)\n");
            true
        }
        Some(m) => {
            out.str("fpu: FPSCR FZ=")
                .u32(m.flush_to_zero.into())
                .str(" DN=")
                .u32(m.default_nan.into());
            let ok = !m.flush_to_zero && !m.default_nan;
            if ok {
                out.str(": ok\n");
            } else {
                out.str(": FLUSH-TO-ZERO OR DEFAULT-NAN IS ON, results are not bit-exact\n");
            }
            ok
        }
    }
}

/// Stack high-water measurement by painting (Cortex-M only).
#[cfg(target_arch = "arm")]
#[allow(unsafe_code)]
pub mod stack {
    /// The paint: a word a running program is unlikely to leave on its stack.
    const PAINT: u32 = 0x5EED_C0DE;
    /// Bytes below the stack pointer left unpainted (this function's callees).
    const MARGIN: usize = 256;
    /// Deepest stack measured: painting all of a 4 MiB RAM would cost millions of
    /// instructions before the probe's step (and megabytes of QEMU trace when counting).
    pub const DEPTH: usize = 32 * 1024;

    unsafe extern "C" {
        /// End of `.bss`/`.uninit`: where the (empty) heap and the free RAM begin.
        static __sheap: u32;
        /// The initial stack pointer (top of RAM).
        static _stack_start: u32;
    }

    /// `(lowest painted address, top of the stack)`, both word-aligned.
    fn bounds() -> (usize, usize) {
        let heap = (&raw const __sheap) as usize;
        let top = ((&raw const _stack_start) as usize) & !3;
        let low = heap.max(top.saturating_sub(DEPTH));
        ((low + 3) & !3, top)
    }

    /// Paints the free RAM from the end of the statics (or [`DEPTH`] bytes below the top
    /// of the stack) up to `MARGIN` bytes below the current stack pointer. Call it early,
    /// from a shallow frame.
    #[inline(never)]
    pub fn paint() {
        let (low, _) = bounds();
        let sp = cortex_m::register::msp::read() as usize;
        let mut p = low;
        while p + 4 <= sp.saturating_sub(MARGIN) {
            // SAFETY: `p` is word-aligned, inside RAM between the end of every static and
            // the live stack (no Rust object lives there; no interrupt is enabled).
            unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
            p += 4;
        }
    }

    /// Bytes of stack used so far at most: from the top of RAM down to the lowest word that
    /// no longer holds the paint.
    #[inline(never)]
    pub fn high_water() -> usize {
        let (low, top) = bounds();
        let mut p = low;
        while p < top {
            // SAFETY: as in `paint`: aligned, inside RAM, read only.
            let v = unsafe { core::ptr::read_volatile(p as *const u32) };
            if v != PAINT {
                break;
            }
            p += 4;
        }
        top - p
    }

    /// The initial stack pointer (top of the stack).
    pub fn top() -> usize {
        bounds().1
    }

    /// The current stack pointer.
    #[inline(always)]
    pub fn sp() -> usize {
        cortex_m::register::msp::read() as usize
    }

    /// Bytes of statics (`.data` + `.bss` + `.uninit`): RAM from its start to the free area.
    pub fn statics(ram_start: usize) -> usize {
        ((&raw const __sheap) as usize).saturating_sub(ram_start)
    }
}
