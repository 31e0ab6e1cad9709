#!/bin/bash
# cmake --install BUILD --prefix TMP, then: TMP/bin/impulse --version answers with the project's
# version, every shipped scene is under share/impulse/scenes (and runs through the installed
# binary's scene reader), and LICENSE, CITATION.cff and the docs are under share/doc/impulse,
# with every file their relative links and images name.
set -u
build=$1 src=$2
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
fail() { echo "test_install: $*" >&2; exit 1; }
cmake --install "$build" --prefix "$prefix" >/dev/null || fail "cmake --install failed"
bin=$prefix/bin/impulse
[ -x "$bin" ] || fail "no $bin"
version=$(sed -n 's/^project(impulse VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")
[ "$("$bin" --version)" = "impulse $version" ] || fail "--version says '$("$bin" --version)', not 'impulse $version'"
n=0
for s in "$src"/media/scenes/*.toml; do
    inst=$prefix/share/impulse/scenes/$(basename "$s")
    cmp -s "$s" "$inst" || fail "$inst missing or different"
    # --events -1 is refused only after the scene is read: a scene it cannot read says so instead.
    out=$("$bin" run "$inst" --events -1 -q --out "$prefix/never" 2>&1)
    case $out in *"run.events"*) ;; *) fail "$inst: not read by the installed binary: $out" ;; esac
    n=$((n + 1))
done
[ "$n" -gt 0 ] || fail "no scenes in $src/media/scenes"
for f in README.md LICENSE CITATION.cff docs/design.md docs/physics.md; do
    [ -f "$prefix/share/doc/impulse/$f" ] || fail "share/doc/impulse/$f missing"
done
# Every relative link and image of the installed README and docs points at an installed file.
doc=$prefix/share/doc/impulse
links=0
for md in "$doc"/README.md "$doc"/docs/*.md; do
    while IFS= read -r target; do
        case $target in http://* | https://* | mailto:* | '#'*) continue ;; esac
        [ -e "$(dirname "$md")/${target%%#*}" ] || fail "${md#"$doc"/} links to $target, which is not installed"
        links=$((links + 1))
    done < <(grep -o '](\([^)]*\))' "$md" | sed 's/^](\(.*\))$/\1/')
done
[ "$links" -gt 0 ] || fail "no relative links found in the installed docs (the check read nothing)"
[ ! -e "$prefix/never" ] || fail "a refused run created its folder"
echo "test_install: $n scenes, the binary and the docs installed under a fresh prefix, $links relative links resolve"
