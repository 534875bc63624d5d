#!/usr/bin/python3
"""The run-time-chosen AVX2/AVX-512 kernels must leave with the vector registers' upper halves
clean (vzeroupper): SSE code that runs after a kernel that leaves them dirty pays on every
instruction on some processors (Zen 5: the explicit engine at K = 10 ran at half speed, since GCC
left out the vzeroupper before the drift-kick kernels' tail call to their scalar tail).

Usage: check_vzeroupper.py BINARY. Disassembles the kernels (functions whose names hold
"_avx2" or "_avx512") and checks every exit (ret, or a jump to another function) that follows a
use of a ymm or zmm register: a vzeroupper must come between them. Exit 1 names the exits that
lack one."""
import re
import subprocess
import sys

binary = sys.argv[1]
text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-C", binary], check=True,
                      capture_output=True, text=True).stdout

functions, name = {}, None
for line in text.splitlines():
    head = re.match(r"^[0-9a-f]+ <(.*)>:$", line)
    if head:
        name = head.group(1)
        functions[name] = []
    elif name is not None and re.match(r"^\s+[0-9a-f]+:\s", line):
        functions[name].append(line.strip())

def base(n):  # the function's name without its parameters
    return n.replace("(anonymous namespace)", "{anonymous}").split("(")[0]


kernels = {n: body for n, body in functions.items()
           if re.search(r"_avx(2|512)", base(n)) and n.startswith("kickgas::")}
if not kernels:
    sys.exit(f"no AVX kernels found in {binary}")

bad = []
for name, body in kernels.items():
    dirty = False
    for insn in body:
        op = insn.split(":", 1)[1].strip()
        mnemonic = op.split()[0] if op else ""
        if mnemonic == "vzeroupper":
            dirty = False
        elif re.search(r"%[yz]mm", op):
            dirty = True
        target = op.split("<", 1)[1].rsplit(">", 1)[0] if "<" in op else ""
        internal = target == name or target.startswith(name + "+")
        leaves = mnemonic == "ret" or (mnemonic == "jmp" and target != "" and not internal)
        if leaves and dirty:
            bad.append(f"{name}: {insn}")
    # (a path that jumps back into the body after an exit is judged in address order: the
    # kernels' exits are at their ends)

print(f"{len(kernels)} AVX kernels checked")
if bad:
    print("exits with the upper halves dirty (no vzeroupper since the last ymm/zmm use):")
    print("\n".join(bad))
    sys.exit(1)
