//! The image's static budgets, read from the ELF with the Arm binutils: section sizes
//! (`arm-none-eabi-size -A`) and the update path's call graph (`arm-none-eabi-objdump -d -C`).
//!
//! The update path starts at the out-of-line entry points the device link keeps for this
//! (`piezogrip_link::device::force_update`, `…::grasp_update`, and for the slip detector's burst
//! `…::detect_burst` and `…::grasp_update_with_slip`) and follows every direct branch to
//! another symbol (`bl`, `b.w`, `b` to `<name>`); an indirect branch (`blx rN`, `bx rN` other
//! than `bx lr`) is reported as such, since its target cannot be read from the code.

use crate::error::{Error, Result};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

/// Section sizes of an image, bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sizes {
    /// Vector table + code.
    pub text: u64,
    /// Constants.
    pub rodata: u64,
    /// Initialised data (also in flash).
    pub data: u64,
    /// Zeroed data.
    pub bss: u64,
}

impl Sizes {
    /// Flash: vector table, .text, .rodata and .data's load image.
    pub fn flash(&self) -> u64 {
        self.text + self.rodata + self.data
    }
    /// Static RAM: .data + .bss (the stack comes on top).
    pub fn ram(&self) -> u64 {
        self.data + self.bss
    }
}

fn tool(name: &str, args: &[&std::ffi::OsStr]) -> Result<String> {
    let out = Command::new(name)
        .args(args)
        .output()
        .map_err(|e| Error::MissingTool {
            tool: name.into(),
            why: e.to_string(),
            install: "apt-get install binutils-arm-none-eabi",
        })?;
    if !out.status.success() {
        return Err(Error::Unexpected {
            got: String::from_utf8_lossy(&out.stderr).into_owned(),
            to: name.into(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The section sizes of `elf`.
pub fn sizes(elf: &Path) -> Result<Sizes> {
    if !elf.is_file() {
        return Err(Error::MissingImage(elf.to_path_buf()));
    }
    let text = tool("arm-none-eabi-size", &["-A".as_ref(), elf.as_os_str()])?;
    Ok(parse_sizes(&text))
}

/// Parses `size -A` output.
pub fn parse_sizes(text: &str) -> Sizes {
    let mut s = Sizes::default();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        let (Some(name), Some(size)) = (it.next(), it.next()) else {
            continue;
        };
        let Ok(n) = size.parse::<u64>() else { continue };
        match name {
            ".vector_table" | ".text" | ".isr_vector" => s.text += n,
            ".rodata" => s.rodata += n,
            ".data" => s.data += n,
            ".bss" | ".uninit" => s.bss += n,
            _ => {}
        }
    }
    s
}

/// One function of the disassembly.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Function {
    /// Instructions (static count).
    pub instructions: usize,
    /// Symbols it branches to directly.
    pub calls: BTreeSet<String>,
    /// Indirect branches (other than the return).
    pub indirect: usize,
    /// Backward branches within the function (a loop, or only a block placed out of order).
    pub backward: usize,
    /// Σ [`cycle_bound`] over its instructions: a bound on one pass through it, if no loop in it
    /// iterates.
    pub cycles: u64,
}

/// An upper bound on an instruction's Cortex-M4 cycles, from the Cortex-M4 Technical Reference
/// Manual's instruction timings (ARM DDI 0439, §3.3, and the FPU's §7.2): branches 1 + 3 for the
/// pipeline refill, loads 2, multiple loads/stores and pushes 1 + N (N registers), +3 when one
/// pops the PC, `sdiv`/`udiv` 12, `vdiv`/`vsqrt` 14, multiply-accumulate FP 3, single FP
/// load/store 2, core↔FP moves 2, everything else 1.
pub fn cycle_bound(mnemonic: &str, operands: &str) -> u32 {
    let m = mnemonic.split('.').next().unwrap_or(mnemonic);
    let regs = || {
        operands
            .split_once('{')
            .and_then(|(_, r)| r.split_once('}'))
            .map_or(1, |(r, _)| {
                r.split(',')
                    .map(|x| match x.trim().split_once('-') {
                        Some((a, b)) => {
                            let n = |s: &str| s.trim_start_matches(['r', 's', 'd']).parse::<u32>();
                            match (n(a), n(b)) {
                                (Ok(a), Ok(b)) if b >= a => b - a + 1,
                                _ => 1,
                            }
                        }
                        None => 1,
                    })
                    .sum::<u32>()
            })
    };
    match m {
        "vdiv" | "vsqrt" => 14,
        "sdiv" | "udiv" => 12,
        "vmla" | "vmls" | "vnmla" | "vnmls" | "vfma" | "vfms" | "vfnma" | "vfnms" => 3,
        "vldr" | "vstr" => 2,
        "vpush" | "vpop" | "vldmia" | "vstmia" | "vldmdb" | "vstmdb" | "vldm" | "vstm" => {
            1 + regs()
        }
        "vmov" if operands.contains('r') && operands.contains('s') => 2,
        "push" | "stmia" | "stmdb" | "stm" | "ldm" | "ldmia" | "ldmdb" => 1 + regs(),
        "pop" => 1 + regs() + if operands.contains("pc") { 3 } else { 0 },
        "cbz" | "cbnz" | "bl" | "blx" | "bx" => 4,
        _ if m.starts_with("ldr") => 2 + if operands.starts_with("pc") { 3 } else { 0 },
        _ if m.starts_with('b')
            && !m.starts_with("bic")
            && !m.starts_with("bfi")
            && !m.starts_with("bfc")
            && !m.starts_with("bkpt") =>
        {
            4
        }
        _ => 1,
    }
}

/// Parses `objdump -d -C` output into functions by symbol.
pub fn parse_disassembly(text: &str) -> BTreeMap<String, Function> {
    let mut out: BTreeMap<String, Function> = BTreeMap::new();
    let mut current: Option<(String, u64)> = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_suffix(">:") {
            if let Some((addr, name)) = rest.split_once(" <") {
                let a = u64::from_str_radix(addr.trim(), 16).unwrap_or(0);
                current = Some((name.to_string(), a));
                out.entry(name.to_string()).or_default();
            }
            continue;
        }
        let Some((name, _)) = &current else { continue };
        // "    4b68:\tf7fd fd66 \tbl\t2638 <sym>"
        let fields: Vec<&str> = line.split('\t').collect();
        if fields.len() < 3 || !fields[0].trim_end().ends_with(':') {
            continue;
        }
        let Ok(here) = u64::from_str_radix(fields[0].trim().trim_end_matches(':'), 16) else {
            continue;
        };
        let mnemonic = fields[2].trim();
        let operands = fields.get(3).map_or("", |s| s.trim());
        let f = out.entry(name.clone()).or_default();
        f.instructions += 1;
        f.cycles += u64::from(cycle_bound(mnemonic, operands));
        let branch = mnemonic.starts_with('b')
            && !mnemonic.starts_with("bic")
            && !mnemonic.starts_with("bfi")
            && !mnemonic.starts_with("bfc")
            && !mnemonic.starts_with("bkpt");
        let cbz = mnemonic.starts_with("cbz") || mnemonic.starts_with("cbnz");
        if (mnemonic.starts_with("bx") || mnemonic.starts_with("blx"))
            && operands != "lr"
            && !operands.contains('<')
        {
            f.indirect += 1;
        }
        if (branch || cbz)
            && let Some((target, sym)) = operands.split_once(" <")
        {
            let target = target.rsplit(',').next().unwrap_or(target).trim();
            let sym = sym.trim_end_matches('>');
            if let Some((base, _off)) = sym.split_once('+') {
                if base == name
                    && let Ok(t) = u64::from_str_radix(target, 16)
                    && t <= here
                {
                    f.backward += 1;
                }
            } else if sym != name {
                f.calls.insert(sym.to_string());
            }
        }
    }
    out
}

/// The functions reachable from `roots` by direct branches.
pub fn reachable(funcs: &BTreeMap<String, Function>, roots: &[&str]) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack: Vec<String> = roots.iter().map(|s| s.to_string()).collect();
    while let Some(f) = stack.pop() {
        if seen.insert(f.clone())
            && let Some(func) = funcs.get(&f)
        {
            stack.extend(func.calls.iter().cloned());
        }
    }
    seen
}

/// Whether `symbol` is a soft-float, integer-helper or libm routine (compiler-builtins' `__aeabi_*`
/// and `__*sf*`/`__*df*` helpers, the libm crate, C math names).
pub fn is_library_routine(symbol: &str) -> bool {
    const MATH: [&str; 14] = [
        "expf", "exp", "logf", "log", "powf", "pow", "sqrtf", "sqrt", "roundf", "round", "fmodf",
        "fmod", "floorf", "ceilf",
    ];
    symbol.starts_with("__")
        || symbol.starts_with("libm::")
        || symbol.starts_with("compiler_builtins::")
        || MATH.contains(&symbol)
}

/// The update path of the image at `elf`: root symbol → reachable functions.
pub fn update_path(elf: &Path) -> Result<BTreeMap<String, Function>> {
    if !elf.is_file() {
        return Err(Error::MissingImage(elf.to_path_buf()));
    }
    let text = tool(
        "arm-none-eabi-objdump",
        &["-d".as_ref(), "-C".as_ref(), elf.as_os_str()],
    )?;
    let funcs = parse_disassembly(&text);
    let roots = [
        "piezogrip_link::device::force_update",
        "piezogrip_link::device::grasp_update",
        // The slip detector over a burst, and the burst's update with the detector's verdict.
        "piezogrip_link::device::detect_burst",
        "piezogrip_link::device::grasp_update_with_slip",
    ];
    for r in roots {
        if !funcs.contains_key(r) {
            return Err(Error::Unexpected {
                got: format!("no symbol {r} in the disassembly"),
                to: "the update-path check".into(),
            });
        }
    }
    let reach = reachable(&funcs, &roots);
    Ok(funcs
        .into_iter()
        .filter(|(k, _)| reach.contains(k))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "\
00002468 <libm::math::expf::expf>:
    2468:\tb580      \tpush\t{r7, lr}
    246a:\tbd80      \tpop\t{r7, pc}

000044fc <piezogrip_link::device::force_update>:
    44fc:\tb5f0      \tpush\t{r4, r5, r6, r7, lr}
    44fe:\td1fd      \tbne.n\t44fc <piezogrip_link::device::force_update>
    4500:\tf7fd fd66 \tbl\t2468 <libm::math::expf::expf>
    4504:\td0fc      \tbeq.n\t4500 <piezogrip_link::device::force_update+0x4>
    4506:\t4770      \tbx\tlr
";

    #[test]
    fn disassembly_parser_finds_calls_loops_and_reachability() {
        let f = parse_disassembly(SAMPLE);
        let u = &f["piezogrip_link::device::force_update"];
        assert_eq!(u.instructions, 5);
        assert_eq!(u.backward, 1);
        assert_eq!(u.indirect, 0);
        assert!(u.calls.contains("libm::math::expf::expf"));
        let r = reachable(&f, &["piezogrip_link::device::force_update"]);
        assert!(r.iter().any(|s| is_library_routine(s)));
        assert!(!is_library_routine(
            "piezogrip_firmware::controller::ForceController::step"
        ));
        assert!(is_library_routine("__aeabi_fdiv"));
        // push 1+5, bne 4, bl 4, beq 4, bx 4.
        assert_eq!(u.cycles, 6 + 4 + 4 + 4 + 4);
    }

    #[test]
    fn cycle_bounds_follow_the_trm() {
        assert_eq!(cycle_bound("vdiv.f32", "s0, s1, s2"), 14);
        assert_eq!(cycle_bound("vadd.f32", "s0, s1, s2"), 1);
        assert_eq!(cycle_bound("vpush", "{d8-d11}"), 5);
        assert_eq!(cycle_bound("pop.w", "{r4, r5, r6, r7, r8, pc}"), 1 + 6 + 3);
        assert_eq!(cycle_bound("ldr", "r0, [r1, #4]"), 2);
        assert_eq!(cycle_bound("vmov", "r0, s0"), 2);
    }

    #[test]
    fn size_output_is_summed_by_region() {
        let s = parse_sizes(
            "x  :\nsection size addr\n.vector_table 1024 0\n.text 19564 1024\n.rodata 1760 20592\n.data 8 536870912\n.bss 4 536870912\n.debug_info 503226 0\n",
        );
        assert_eq!(s.flash(), 1024 + 19564 + 1760 + 8);
        assert_eq!(s.ram(), 12);
    }
}
