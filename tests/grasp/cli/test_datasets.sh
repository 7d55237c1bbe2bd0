#!/usr/bin/env bash
# scripts/fetch_datasets.sh (README "Datasets"), no network:
#   verify   --verify on the data folder (all datasets, and --only pcl)
#   damaged  --verify on a copy of its pcl/ with one byte changed, one file
#            removed, one truncated and one added: each is named, exit 1
#   fetch    fetches from local bare git repositories made here: a small made-up
#            dataset (renamed file, sparse, no line-ending filters, commit override,
#            checksum mismatch, unreachable source, missing upstream file: DEST
#            untouched on every failure), then, when the data folder is there,
#            three of the real pcl/ manifest entries (the renamed intrinsics.xml
#            among them) from a repository with PCL's layout
# Usage: test_datasets.sh verify|damaged|fetch FETCH_SCRIPT DATA_DIR
# Exit 77 (skipped) for verify and damaged when DATA_DIR/pcl is absent.
set -u
mode="$1"; fetch="$2"; data="$3"
manifest="$(dirname "$fetch")/datasets.sha256"
# shellcheck source=tests/grasp/cli/check.sh
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"
unset VSGRASP_DATA VSGRASP_DATA_MANIFEST VSGRASP_DATA_GIT_BASE
# The developer's git configuration stays out of it.
export GIT_CONFIG_NOSYSTEM=1 GIT_CONFIG_GLOBAL="$tmp/gitconfig"
: > "$GIT_CONFIG_GLOBAL"

need_data() {
  if [ ! -d "$data/pcl" ]; then
    echo "skipped: $data/pcl not found (the datasets are absent; scripts/fetch_datasets.sh fetches them)"
    exit 77
  fi
}
snapshot() { (cd "$1" 2> /dev/null && find . -print0 | LC_ALL=C sort -z | xargs -0 ls -ld --time-style=+%s 2>&1) | md5sum; }
ran() { local out="$1"; shift; "$@" > "$out" 2>&1; echo "exit $?" >> "$out"; }  # OUT cmd...: output and exit code
no_temp_left() { local t; for t in "$1"/.vsgrasp-data-fetch.*; do [ ! -e "$t" ] || return 1; done; }
flip_byte() {  # FILE OFFSET: one byte becomes another, size unchanged
  local b; b="$(od -An -tu1 -j"$2" -N1 "$1" | tr -d ' ')"
  # shellcheck disable=SC2059
  printf "\\$(printf %03o $(((b + 1) % 256)))" | dd of="$1" bs=1 seek="$2" conv=notrunc status=none
}
# An upstream: a bare repository at $tmp/upstream/OWNER/REPO.git that, like GitHub,
# serves partial clones and commits by id.
upstream="$tmp/upstream"
new_upstream() {
  git init -q --bare "$upstream/$1.git"
  git -C "$upstream/$1.git" config uploadpack.allowFilter true
  git -C "$upstream/$1.git" config uploadpack.allowAnySHA1InWant true
  git init -q "$tmp/work-${1//\//-}"
}
commit_upstream() {  # OWNER/REPO MESSAGE: commits the work tree, pushes, prints the commit
  local w="$tmp/work-${1//\//-}"
  git -C "$w" -c core.safecrlf=false add -A && git -C "$w" -c user.name=test -c user.email=test@example.invalid commit -qm "$2" &&
    git -C "$w" push -q "$upstream/$1.git" HEAD:refs/heads/main && git -C "$w" rev-parse HEAD
}
file_line() {  # WORK COMMIT LOCAL UPSTREAM: a manifest line for UPSTREAM as committed, stored as LOCAL
  git -C "$1" show "$2:$4" > "$tmp/blob"
  echo "file $(sha256sum < "$tmp/blob" | cut -d' ' -f1) $(stat -c %s "$tmp/blob") $3 $4"
}

case "$mode" in
verify)
  need_data
  nfiles="$(grep -c '^file ' "$manifest")"
  check verify-data 0 "^verify: .*: OK, $nfiles files, [0-9]+ B .*match the manifest \(datasets: pcl mosd oxford opencv mcap rosbag2\)" -- \
    "$fetch" --verify "$data"
  check verify-only-pcl 0 "OK, $(grep -c '^file [^ ]* [^ ]* pcl/' "$manifest") files.*\(datasets: pcl\)" -- \
    "$fetch" --verify "$data" --only pcl
  check verify-unknown-dataset 1 "--only: unknown dataset 'kinect' \(the manifest has: pcl mosd oxford opencv mcap rosbag2\)" -- \
    "$fetch" --verify "$data" --only pcl,kinect
  check verify-no-folder 1 "nowhere: no such folder" -- "$fetch" --verify "$tmp/nowhere"
  ;;
damaged)
  need_data
  mkdir "$tmp/copy" && cp -r "$data/pcl" "$tmp/copy/" && chmod -R u+w "$tmp/copy"
  flip_byte "$tmp/copy/pcl/grabber_sequences/intrinsics.xml" 100
  rm "$tmp/copy/pcl/grabber_sequences/tiff/frame_20121214T142256.068683_rgb.tiff"
  head -c 1000 "$data/pcl/grabber_sequences/pcd/frame_20121214T142256.332395.pcd" \
    > "$tmp/copy/pcl/grabber_sequences/pcd/frame_20121214T142256.332395.pcd"
  echo "my notes" > "$tmp/copy/pcl/notes.txt"
  v=("$fetch" --verify "$tmp/copy" --only pcl)
  check damaged-byte 1 "^differs: pcl/grabber_sequences/intrinsics.xml: sha256 [0-9a-f]{64}, the manifest says 3998389e" -- "${v[@]}"
  check damaged-removed 1 "^missing: pcl/grabber_sequences/tiff/frame_20121214T142256.068683_rgb.tiff$" -- "${v[@]}"
  check damaged-truncated 1 "^differs: pcl/grabber_sequences/pcd/frame_20121214T142256.332395.pcd: 1000 B, the manifest says 1810692 B$" -- "${v[@]}"
  check damaged-extra 1 "^extra: pcl/notes.txt$" -- "${v[@]}"
  check damaged-summary 1 "^verify: .*copy: 1 missing, 2 differing, 1 extra; 8 files match \(datasets: pcl\)$" -- "${v[@]}"
  check damaged-whole-dataset-missing 1 "^missing: mosd/ \(the whole dataset, 47 files\)$" -- "$fetch" --verify "$tmp/copy"
  ;;
fetch)
  # ---- A made-up dataset "alpha" from example/alpha ----
  new_upstream example/alpha
  w="$tmp/work-example-alpha"
  mkdir -p "$w/docs" "$w/data/deep" "$w/shared"
  printf 'line one\nline two\n' > "$w/docs/a.txt"
  head -c 20000 /dev/urandom > "$w/data/deep/b.bin"
  printf '<frame id="1"/>\n' > "$w/shared/frame_1.xml"
  head -c 100000 /dev/urandom > "$w/unrelated.bin"
  # Checked out, a.txt would get CRLF; the fetch must take the bytes as committed.
  printf '*.txt text eol=crlf\n' > "$w/.gitattributes"
  c1="$(commit_upstream example/alpha "first")"
  printf 'line one, changed\nline two\n' > "$w/docs/a.txt"
  c2="$(commit_upstream example/alpha "second")"
  {
    echo "source alpha example/alpha $c1"
    file_line "$w" "$c1" alpha/a.txt docs/a.txt
    file_line "$w" "$c1" alpha/deep/b.bin data/deep/b.bin
    file_line "$w" "$c1" alpha/renamed.xml shared/frame_1.xml
  } > "$tmp/alpha.sha256"
  m=(--manifest "$tmp/alpha.sha256")
  export VSGRASP_DATA_GIT_BASE="file://$upstream"
  mkdir "$tmp/dests"

  check fetch 0 "^fetch: .*/dests/one: alpha: 3 files, 0.0 MB, sizes and sha256 checked$" -- \
    "$fetch" "$tmp/dests/one" "${m[@]}"
  check fetch-bytes-as-committed 0 "^line one$" -- cat "$tmp/dests/one/alpha/a.txt"
  check fetch-no-crlf 1 "" -- grep -q $'\r' "$tmp/dests/one/alpha/a.txt"
  check fetch-binary 0 "" -- cmp "$w/data/deep/b.bin" "$tmp/dests/one/alpha/deep/b.bin"
  check fetch-renamed 0 "" -- cmp "$w/shared/frame_1.xml" "$tmp/dests/one/alpha/renamed.xml"
  check fetch-only-manifest-files 0 "^3$" -- bash -c "find '$tmp/dests/one' -type f | wc -l"
  check fetch-verify 0 "OK, 3 files" -- "$fetch" --verify "$tmp/dests/one" "${m[@]}"
  check fetch-no-temporary 0 "" -- no_temp_left "$tmp/dests"
  # Already there and complete: nothing is downloaded (the source is unreachable now).
  check fetch-again-skips 0 "alpha: already complete in .*/dests/one, skipped" -- \
    env VSGRASP_DATA_GIT_BASE="file://$tmp/nowhere" "$fetch" "$tmp/dests/one" "${m[@]}"

  # The second commit's a.txt differs from the manifest: named, DEST untouched.
  ran "$tmp/mismatch.out" env VSGRASP_DATA_COMMIT_ALPHA="$c2" "$fetch" "$tmp/dests/two" "${m[@]}"
  check mismatch 0 "^fetch_datasets: differs: alpha/a.txt: 27 B, the manifest says 18 B$" -- cat "$tmp/mismatch.out"
  check mismatch-nothing-written 0 "do not match the manifest .*alpha.sha256; nothing was written to .*/dests/two$" -- \
    cat "$tmp/mismatch.out"
  check mismatch-exit 0 "^exit 1$" -- cat "$tmp/mismatch.out"
  check mismatch-no-dest 1 "" -- test -e "$tmp/dests/two"
  mkdir -p "$tmp/dests/three/beta" && echo keep > "$tmp/dests/three/beta/keep.txt"
  before="$(snapshot "$tmp/dests/three")"
  check mismatch-existing-dest 1 "differs: alpha/a.txt" -- \
    env VSGRASP_DATA_COMMIT_ALPHA="$c2" "$fetch" "$tmp/dests/three" "${m[@]}"
  check mismatch-dest-untouched 0 "^$before$" -- snapshot "$tmp/dests/three"
  check mismatch-no-temporary 0 "" -- no_temp_left "$tmp/dests"
  # The commit override fetches that commit (here with a manifest that matches it).
  sed "s/^source alpha example\/alpha .*/source alpha example\/alpha $c1/; /alpha\/a.txt/d" "$tmp/alpha.sha256" > "$tmp/alpha2.sha256"
  file_line "$w" "$c2" alpha/a.txt docs/a.txt >> "$tmp/alpha2.sha256"
  check commit-override 0 "alpha: 3 files, 0.0 MB, from example/alpha@$c2" -- \
    env VSGRASP_DATA_COMMIT_ALPHA="$c2" "$fetch" "$tmp/dests/four" --manifest "$tmp/alpha2.sha256"

  # Unreachable source; an upstream path not in the commit; a partial dataset in DEST.
  check unreachable 1 "alpha: cannot fetch example/alpha@$c1 from file://$tmp/nowhere/example/alpha.git: .*" -- \
    env VSGRASP_DATA_GIT_BASE="file://$tmp/nowhere" "$fetch" "$tmp/dests/five" "${m[@]}"
  check unreachable-no-dest 1 "" -- test -e "$tmp/dests/five"
  { cat "$tmp/alpha.sha256"; echo "file $(printf '0%.0s' {1..64}) 5 alpha/gone.txt docs/gone.txt"; } > "$tmp/gone.sha256"
  check upstream-file-missing 1 "alpha/gone.txt: its upstream file docs/gone.txt is not in example/alpha@$c1" -- \
    "$fetch" "$tmp/dests/six" --manifest "$tmp/gone.sha256"
  check upstream-file-missing-no-dest 1 "" -- test -e "$tmp/dests/six"
  mkdir -p "$tmp/dests/seven/alpha" && echo partial > "$tmp/dests/seven/alpha/a.txt"
  check partial-dataset-in-dest 1 "seven/alpha exists and does not match the manifest \(above\); nothing was fetched" -- \
    "$fetch" "$tmp/dests/seven" "${m[@]}"
  check partial-dataset-kept 0 "^partial$" -- cat "$tmp/dests/seven/alpha/a.txt"
  printf 'source alpha example/alpha %s\nfile 123 4 alpha/x x\n' "$c1" > "$tmp/bad.sha256"
  check bad-manifest 1 "bad.sha256:2: expected 'file SHA256 SIZE LOCAL_PATH UPSTREAM_PATH'" -- \
    "$fetch" "$tmp/dests/eight" --manifest "$tmp/bad.sha256"

  # ---- Real manifest entries of pcl/ (the renamed intrinsics among them), from a
  # repository laid out as PointCloudLibrary/pcl; a subset keeps it quick ----
  if [ -d "$data/pcl" ]; then
    new_upstream PointCloudLibrary/pcl
    w="$tmp/work-PointCloudLibrary-pcl"
    { grep '^source pcl ' "$manifest"
      grep -E '^file [^ ]+ [^ ]+ pcl/grabber_sequences/(intrinsics.xml|pcd/frame_20121214T142255.814212.pcd|tiff/frame_20121214T142255.814212_depth.tiff) ' "$manifest"
    } > "$tmp/pcl.sha256"
    while read -r _ _ _ local up; do
      mkdir -p "$w/$(dirname "$up")" && cp "$data/$local" "$w/$up"
    done < <(grep '^file ' "$tmp/pcl.sha256")
    for x in frame_20121214T142256.068683.xml frame_20121214T142256.332395.xml; do  # the other two copies
      cp "$w/test/grabber_sequences/pclzf/frame_20121214T142255.814212.xml" "$w/test/grabber_sequences/pclzf/$x"
    done
    echo "not a dataset file" > "$w/test/README.txt"
    chmod -R u+w "$w"
    p1="$(commit_upstream PointCloudLibrary/pcl "PCL's test data layout")"
    flip_byte "$w/test/grabber_sequences/pclzf/frame_20121214T142255.814212.xml" 100
    p2="$(commit_upstream PointCloudLibrary/pcl "one byte changed")"
    check pcl-fetch 0 "fetch: .*/dests/pcl: pcl: 3 files, 2.4 MB, sizes and sha256 checked" -- \
      env VSGRASP_DATA_COMMIT_PCL="$p1" "$fetch" "$tmp/dests/pcl" --manifest "$tmp/pcl.sha256"
    check pcl-fetch-verify 0 "OK, 3 files" -- "$fetch" --verify "$tmp/dests/pcl" --manifest "$tmp/pcl.sha256"
    check pcl-renamed-intrinsics 0 "" -- cmp "$data/pcl/grabber_sequences/intrinsics.xml" "$tmp/dests/pcl/pcl/grabber_sequences/intrinsics.xml"
    ran "$tmp/pcl2.out" env VSGRASP_DATA_COMMIT_PCL="$p2" "$fetch" "$tmp/dests/pcl2" --manifest "$tmp/pcl.sha256"
    check pcl-mismatch 0 "^fetch_datasets: differs: pcl/grabber_sequences/intrinsics.xml: sha256 [0-9a-f]{64}, the manifest says 3998389e" -- \
      cat "$tmp/pcl2.out"
    check pcl-mismatch-exit 0 "^exit 1$" -- cat "$tmp/pcl2.out"
    check pcl-mismatch-no-dest 1 "" -- test -e "$tmp/dests/pcl2"
  else
    echo "skip: the real pcl/ entries ($data/pcl not found)"
  fi
  ;;
*) echo "usage: test_datasets.sh verify|damaged|fetch FETCH_SCRIPT DATA_DIR"; exit 2 ;;
esac

echo "datasets $mode: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
