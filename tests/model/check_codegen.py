#!/usr/bin/env python3
"""Honesty test of the committed generated code: runs model/derive/derive_amm.py into a temporary
directory and fails on any byte of difference with model/generated/ (never edit it by hand)."""
import filecmp
import os
import subprocess
import sys
import tempfile


def main():
    script, committed = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, script, tmp], check=True)
        names = sorted(os.listdir(tmp))
        bad = [n for n in names
               if not os.path.exists(os.path.join(committed, n))
               or not filecmp.cmp(os.path.join(tmp, n), os.path.join(committed, n), shallow=False)]
        extra = sorted(set(os.listdir(committed)) - set(names))
        if bad or extra:
            print(f"generated code differs from the derivation: {bad} {extra}\n"
                  f"regenerate with: {sys.executable} {script}")
            return 1
        print(f"generated code matches the derivation: {names}")
        return 0


if __name__ == "__main__":
    sys.exit(main())
