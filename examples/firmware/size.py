#!/usr/bin/env python3
"""Size and stack report of the firmware image, from `llvm-objdump` (rustup component
`llvm-tools`): .text of the whole image and of `control_step` with every function it calls,
the worst-case stack of `control_step` (its frame plus the deepest chain of callees' frames,
read from each prologue's push / vpush / sub sp; the code has no recursion and no dynamic
stack), and which math and soft-float routines are linked. Exits with an error if the f32
image links a soft-double helper (`__adddf3`, `__muldf3`, `__aeabi_f2d`, …) or libm's software
`sqrtf`.

Usage: size.py [ELF] [--step NAME]... [--mcpu CPU] [--f64]
  ELF      default: target/thumbv7em-none-eabihf/release/firmware
  --step   a control-step function to report (default: control_step); one line each,
           `step NAME code BYTES stack BYTES`, for qemu.sh
  --mcpu   the core to disassemble for (cortex-m7 for the double-precision image)
  --f64    a double-precision image: the f32 checks (vsqrt.f32 present) are not made
"""
import argparse
import glob
import re
import subprocess
import sys

parser = argparse.ArgumentParser()
parser.add_argument("elf", nargs="?", default="target/thumbv7em-none-eabihf/release/firmware")
parser.add_argument("--step", action="append")
parser.add_argument("--mcpu", default="cortex-m4")
parser.add_argument("--f64", action="store_true")
options = parser.parse_args()
elf = options.elf
steps = options.step or ["control_step"]
sysroot = subprocess.run(["rustc", "--print", "sysroot"], capture_output=True, text=True, check=True).stdout.strip()
tools = glob.glob(f"{sysroot}/lib/rustlib/*/bin/llvm-objdump")
if not tools:
    sys.exit("size.py: llvm-objdump not found: rustup component add llvm-tools")
objdump = tools[0]

# Function symbols and sizes.
functions = {}
for line in subprocess.run([objdump, "-t", elf], capture_output=True, text=True, check=True).stdout.splitlines():
    m = re.match(r"^([0-9a-f]{8}) .* F (\S+)\s+([0-9a-f]{8}) (.+)$", line)
    if m and m.group(2) == ".text":
        name = m.group(4).removeprefix(".hidden ")
        functions[name] = (int(m.group(1), 16) & ~1, int(m.group(3), 16))
sections = {}
for line in subprocess.run([objdump, "-h", elf], capture_output=True, text=True, check=True).stdout.splitlines():
    m = re.match(r"^\s*\d+\s+(\S+)\s+([0-9a-f]{8})\s", line)
    if m:
        sections[m.group(1)] = int(m.group(2), 16)

# Per function: the stack its prologue reserves, and whom it calls.
frame, calls, current = {}, {}, None
disassembly = subprocess.run([objdump, "-d", f"--mcpu={options.mcpu}", "--no-show-raw-insn", elf], capture_output=True, text=True, check=True).stdout
for line in disassembly.splitlines():
    m = re.match(r"^[0-9a-f]{8} <(.+)>:$", line)
    if m:
        current = m.group(1)
        frame[current], calls[current] = 0, set()
        in_prologue = True
        continue
    if current is None or ":" not in line:
        continue
    insn = line.split(":", 1)[1].strip()
    op, _, args = insn.partition("\t")
    if in_prologue:
        regs = re.search(r"\{(.*)\}", args)
        if op in ("push", "push.w") and regs:
            frame[current] += 4 * len(regs.group(1).split(","))
            continue
        if op == "vpush" and regs:
            frame[current] += sum(8 if r.strip().startswith("d") else 4 for r in regs.group(1).split(","))
            continue
        sub = re.match(r"sp,\s*(?:sp,\s*)?#(0x[0-9a-f]+|\d+)", args)
        if op in ("sub", "sub.w", "subw") and sub:
            frame[current] += int(sub.group(1), 0)
            continue
        # str rX, [sp, #-n]! pushes one register.
        pre = re.match(r"r\d+, \[sp, #-(0x[0-9a-f]+|\d+)\]!", args)
        if op in ("str", "str.w") and pre:
            frame[current] += int(pre.group(1), 0)
            continue
        if op in ("add", "mov") and "r7" in args:
            continue
        in_prologue = False
    target = re.search(r"<([^>+]+)>", args)
    if op in ("bl", "blx") and target:
        calls[current].add(target.group(1))
    # A tail call branches to the start of another function.
    if op in ("b", "b.w") and target and target.group(1) != current and "+" not in args.split("<", 1)[1]:
        calls[current].add(target.group(1))


def deepest(f, seen=()):
    """The worst-case stack below a call of `f` and the chain of calls that needs it."""
    if f in seen:
        sys.exit(f"size.py: recursion through {f}")
    below = [deepest(c, seen + (f,)) for c in calls.get(f, ())]
    depth, chain = max(below, default=(0, []))
    return frame.get(f, 0) + depth, [f] + chain


def stack(f):
    return deepest(f)[0]


def reachable(f, out):
    if f not in out:
        out.add(f)
        for c in calls.get(f, ()):
            reachable(c, out)
    return out


print(f"image: .text {sections.get('.text', 0)} bytes; flash (.vector_table + .text + .rodata + .data) "
      f"{sum(sections.get(s, 0) for s in ('.vector_table', '.text', '.rodata', '.data'))} bytes")
linked = sorted(n for n in functions if re.search(r"(sin|cos|sqrt|__aeabi_[a-z0-9]+|__(add|mul|sub|div)[sd]f3)", n))
def short_name(n):
    """The last path segment of a mangled name: `sincosf`, `__adddf3`."""
    builtin = re.search(r"(__[a-z0-9_]+)$", n)
    if not n.startswith(("_ZN", "_R")) or (n.startswith("_R") and builtin):
        return builtin.group(1).lstrip("_").join(["__", ""]) if builtin else n
    segments = []
    i = 0
    while i < len(n):
        m = re.match(r"\d+", n[i:])
        if not m:
            i += 1
            continue
        k = int(m.group(0))
        start = i + len(m.group(0))
        segments.append(n[start:start + k])
        i = start + k
    names = [s for s in segments if not re.fullmatch(r"h[0-9a-f]{16}", s)]
    return names[-1] if names else n


short = [short_name(n) for n in linked]
for name in steps:
    if name not in functions:
        sys.exit(f"size.py: no function {name} in {elf}")
    step = reachable(name, set())
    step_text = sum(functions.get(f, (0, 0))[1] for f in step)
    print(f"{name}: {functions[name][1]} bytes of .text; with everything it calls {step_text} bytes "
          f"({len(step)} functions)")
    print(f"{name} stack: {stack(name)} bytes worst case (own frame {frame[name]} bytes)")
    print(f"{name} deepest calls: " + " > ".join(f"{short_name(c)} {frame.get(c, 0)}" for c in deepest(name)[1]))
    print(f"step {name} code {step_text} stack {stack(name)}")
print("math and soft-float routines: " + ", ".join(f"{s} {functions[n][1]} B" for s, n in zip(short, linked)))

# The f32 image must not compute in double (libm's sincosf did, through these helpers) nor
# take square roots in software (libm's sqrtf) where the FPU has vsqrt.f32.
double = [s for s in short if s in ("__adddf3", "__muldf3", "__aeabi_f2d", "__aeabi_dadd", "__aeabi_dmul")]
if double:
    sys.exit(f"size.py: soft-double helpers linked into the f32 image: {', '.join(double)}")
if "sqrtf" in short:
    sys.exit("size.py: libm's software sqrtf is linked; the FPU's vsqrt.f32 should be used")
if options.f64:
    sys.exit(0)
if "vsqrt.f32" not in disassembly:
    sys.exit("size.py: no vsqrt.f32 in the image: the FPU's square root is not used")
print(f"FPU square roots (vsqrt.f32): {disassembly.count('vsqrt.f32')}")
