# SPDX-License-Identifier: MIT
"""The plugin's load guard: yade starts whatever happens, and a plugin built for another yade
registers nothing and says so in one line.

    /usr/bin/python3 tests/yade/plugin_guard.py BUILD_PLUGIN_DIR YADE_LIBDIR

Makes yade prefixes of its own (symlinks to YADE_LIBDIR's entries plus a copy of the built
plugin folder) and starts `yade -n -x` on a script that reports whether PolyEllipsoid exists:
- the plugin as built: the classes are there, no 'polyell:' line;
- its manifest naming another libyade build-id (as after a yade upgrade): yade starts, no class,
  exactly one 'polyell:' line naming both build-ids;
- no manifest: yade starts, no class, one line;
- a class library that cannot be loaded (not an ELF file): yade starts, no class, one line.
"""
import os
import shutil
import subprocess
import sys
import tempfile

plugin_dir, libdir = sys.argv[1], sys.argv[2]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def prefix(edit):
    """A yade prefix whose libDir holds the system's entries and an edited plugin copy."""
    root = tempfile.mkdtemp(prefix="polyell-guard-")
    tree = os.path.join(root, "lib", "x86_64-linux-gnu", "yade-double")
    os.makedirs(tree)
    for e in os.listdir(libdir):
        if e != "polyell":
            os.symlink(os.path.join(libdir, e), os.path.join(tree, e))
    shutil.copytree(plugin_dir, os.path.join(tree, "polyell"))
    edit(os.path.join(tree, "polyell"))
    return root


def start(root):
    script = os.path.join(root, "probe.py")
    with open(script, "w") as f:
        f.write("import sys\nfrom yade import wrapper\n"
                "print('HAS_POLYELLIPSOID', hasattr(wrapper, 'PolyEllipsoid'))\nsys.exit(0)\n")
    env = dict(os.environ, YADE_PREFIX=root)
    p = subprocess.run(["yade", "-n", "-x", script], capture_output=True, text=True, env=env,
                       timeout=120, stdin=subprocess.DEVNULL)
    out = p.stdout + p.stderr
    lines = [ln for ln in out.splitlines() if ln.startswith("polyell:")]
    return p.returncode, "HAS_POLYELLIPSOID True" in out, "HAS_POLYELLIPSOID False" in out, lines


def manifest(folder):
    return os.path.join(folder, "polyell_yade.manifest")


def other_build_id(folder):
    with open(manifest(folder)) as f:
        text = f.read()
    with open(manifest(folder), "w") as f:
        f.write("\n".join("libyade_build_id=" + "0" * 40 if ln.startswith("libyade_build_id=") else ln
                          for ln in text.splitlines()) + "\n")


def unloadable_classes(folder):
    with open(os.path.join(folder, "polyell_yade.so"), "wb") as f:
        f.write(b"not a shared library\n")


rc, has, hasnt, lines = start(prefix(lambda folder: None))
check(rc == 0 and has and not lines, f"as built: classes registered, no guard line (rc {rc}, {lines})")

with open(manifest(plugin_dir)) as f:
    built_for = [ln.split("=", 1)[1] for ln in f.read().splitlines() if ln.startswith("libyade_build_id=")][0]
rc, has, hasnt, lines = start(prefix(other_build_id))
check(rc == 0 and hasnt and len(lines) == 1 and "0" * 40 in lines[0] and built_for in lines[0],
      f"other libyade build-id: yade starts, nothing registered, one line naming both ids (rc {rc}): {lines}")

rc, has, hasnt, lines = start(prefix(lambda folder: os.unlink(manifest(folder))))
check(rc == 0 and hasnt and len(lines) == 1, f"no manifest: yade starts, one line (rc {rc}): {lines}")

rc, has, hasnt, lines = start(prefix(unloadable_classes))
check(rc == 0 and hasnt and len(lines) == 1, f"broken class library: yade starts, one line (rc {rc}): {lines}")
print(f"{len(failures)} failed" if failures else "all passed")
sys.exit(1 if failures else 0)
