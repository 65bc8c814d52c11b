"""The README's command-line synopsis names exactly the flags that `psfm <command> --help`
lists, for every command: a flag added to the CLI without the README (or the other way
round) fails ctest `readme_synopsis`.

usage: readme_synopsis.py PSFM README.md
"""
import re
import subprocess
import sys

FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")


def synopsis(readme):
    """{command: set of flags} from the README's ```sh block under '## Command line'."""
    text = open(readme, encoding="utf-8").read()
    section = text.split("## Command line", 1)[1]
    block = section.split("```sh", 1)[1].split("```", 1)[0]
    flags, command = {}, None
    for line in block.splitlines():
        match = re.match(r"\s*psfm (\w+)", line)
        if match:
            command = match.group(1)
            line = line[match.end():]
        if command:
            flags.setdefault(command, set()).update(FLAG.findall(line))
    return flags


def help_flags(psfm, command):
    """The flags `psfm COMMAND --help` describes: those that start an option line."""
    out = subprocess.run([psfm, command, "--help"], capture_output=True, text=True)
    text = out.stdout + out.stderr
    flags = set()
    for line in text.splitlines():
        match = re.match(r"\s{2}(?:-\w, )?(--[a-z][a-z0-9-]*)", line)
        if match:
            flags.add(match.group(1))
    return flags, text


def main():
    psfm, readme = sys.argv[1:3]
    documented = synopsis(readme)
    failures = []
    for command, flags in sorted(documented.items()):
        listed, text = help_flags(psfm, command)
        if not listed:
            if "unknown command" in text or "not built" in text:
                print(f"{command}: not in this build, skipped")
                continue
            failures.append(f"psfm {command} --help lists no options:\n{text}")
            continue
        listed.discard("--help")
        flags = flags - {"--help"}
        if listed - flags:
            failures.append(f"psfm {command}: in --help, not in README's synopsis: "
                            + " ".join(sorted(listed - flags)))
        if flags - listed:
            failures.append(f"psfm {command}: in README's synopsis, not in --help: "
                            + " ".join(sorted(flags - listed)))
        print(f"{command}: {len(listed)} options")
    if failures:
        print("\n".join(failures))
        sys.exit(1)


if __name__ == "__main__":
    main()
