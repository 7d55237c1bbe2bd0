#!/usr/bin/env bash
# The third-party datasets vsgrasp is tested and benchmarked on (README "Datasets"):
# fetched from their upstream git repositories at fixed commits and checked
# file by file against the sha256 manifest scripts/datasets.sha256.
#
#   scripts/fetch_datasets.sh [DEST] [--only NAME[,NAME...]]
#       Fetch the datasets (default: all in the manifest) into DEST (default
#       $VSGRASP_DATA, else ${XDG_DATA_HOME:-~/.local/share}/vsgrasp/data).
#       Per source a shallow (depth 1), blob-less, sparse git fetch of the
#       named commit; only the manifest's files are taken, each from its
#       upstream path (the manifest maps upstream path -> local path). Every
#       file is checked (size, sha256) in a temporary folder beside DEST, and
#       only then moved into DEST; on any failure DEST is left as it was and
#       the exit code is 1. A dataset already in DEST that verifies is skipped;
#       one that does not is an error (move it away, or --verify it).
#   scripts/fetch_datasets.sh --verify DIR [--only NAME[,NAME...]]
#       Check DIR against the manifest: prints every missing, differing and
#       extra file of the selected datasets' folders, exit 1 if there is any.
#       Entries of DIR outside the dataset folders (e.g. a README) are ignored.
#   scripts/fetch_datasets.sh --where
#       Print the data folder the project uses: $VSGRASP_DATA if set, else
#       ../shared/data beside the repository if it exists, else the default DEST.
#   scripts/fetch_datasets.sh --list
#       The datasets of the manifest: source, commit, file count, size.
#   scripts/fetch_datasets.sh --make-manifest DIR > scripts/datasets.sha256
#       Maintainers: write the manifest from a complete data folder, with the
#       sources and the upstream-path mapping of this script.
#
# Options: --manifest FILE (or $VSGRASP_DATA_MANIFEST): another manifest.
# Environment, for mirrors and tests (the checksums still decide):
#   VSGRASP_DATA_GIT_BASE     URL base of the git sources, default https://github.com;
#                             a source owner/repo is fetched from BASE/owner/repo.git
#   VSGRASP_DATA_COMMIT_NAME  commit to fetch for dataset NAME (upper case, e.g.
#                             VSGRASP_DATA_COMMIT_PCL) instead of the manifest's
set -euo pipefail

prog="fetch_datasets"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
manifest="${VSGRASP_DATA_MANIFEST:-$here/datasets.sha256}"
git_base="${VSGRASP_DATA_GIT_BASE:-https://github.com}"
default_dest="${XDG_DATA_HOME:-$HOME/.local/share}/vsgrasp/data"

die() { echo "$prog: error: $*" >&2; exit 1; }
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
last_err() { tr -d '\000' < "$1" | grep -av '^[[:space:]]*$' | tail -n 2 | tr '\n' ' ' | sed 's/ $//'; }
mb() { awk -v b="$1" 'BEGIN { printf "%.1f MB", b / 1e6 }'; }

# ---- For --make-manifest only: the sources and where each local file comes from ----
# Fetch and --verify read nothing of this; they read the manifest.
make_sources=(
  # name    owner/repo               commit
  "pcl      PointCloudLibrary/pcl    1fdb03883eab28f642e938d9bf4d317903212cb4"
  "mosd     PointCloudLibrary/data   5c26bdd0591ba150b91858b5c9fe5e91cb39ae86"
  "oxford   SuborbitalPigeon/fyp     0e0bc2205596164eb55c295d3e8d021ad80015b1"
  # The shared snapshot came from the fork 2lambda123/opencv@cde99ec0, whose
  # samples/data is the same tree as at this, its last upstream commit.
  "opencv   opencv/opencv            0052d46b8e33c7bfe0e1450e4bff28b88f455570"
  # The MCAP project's conformance suite (416 .mcap files, each with its expected records).
  "mcap     foxglove/mcap            95d0673564eac0b27fd9a8616083fdd47c4c2ec7"
  # rosbag2's own test recordings, both storages, with their folder layout.
  "rosbag2  ros2/rosbag2             25304dd36e51cc0fbccf148fded2dd4ba5ccba35"
)
upstream_path() {  # LOCAL_PATH -> upstream path in its source repository ("" if unknown)
  case "$1" in
    # One of three identical per-frame files, renamed.
    pcl/grabber_sequences/intrinsics.xml) echo "test/grabber_sequences/pclzf/frame_20121214T142255.814212.xml" ;;
    pcl/*) echo "test/${1#pcl/}" ;;
    mosd/learn*.pcd) echo "segmentation/mOSD/learn/${1#mosd/}" ;;
    mosd/mOSD_README.md) echo "segmentation/mOSD/README.md" ;;
    mosd/PointCloudLibrary-data_LICENSE.txt) echo "LICENSE" ;;
    oxford/graf/* | oxford/boat/*) echo "performance/${1#oxford/}" ;;
    opencv/*) echo "samples/data/${1#opencv/}" ;;
    mcap/LICENSE | rosbag2/LICENSE) echo "LICENSE" ;;
    mcap/conformance/*) echo "tests/conformance/data/${1#mcap/conformance/}" ;;
    rosbag2/*) echo "${1#rosbag2/}" ;;
    *) echo "" ;;
  esac
}

# ---- The manifest ----
declare -A src_repo=() src_commit=() f_sha=() f_size=() f_up=()
datasets=()   # in manifest order
files=()      # local paths, in manifest order
safe_path='^[A-Za-z0-9._-]+(/[A-Za-z0-9._-]+)*$'
load_manifest() {
  [ -f "$manifest" ] || die "$manifest: manifest not found"
  local n=0 kind a b c d e
  while read -r kind a b c d e; do
    n=$((n + 1))
    case "$kind" in
      "" | "#"*) continue ;;
      source)
        [[ -n "$c" && -z "$d" && "$a" =~ ^[a-z0-9_]+$ && "$b" =~ ^[A-Za-z0-9._-]+/[A-Za-z0-9._-]+$ ]] ||
          die "$manifest:$n: expected 'source NAME OWNER/REPO COMMIT'"
        [ -z "${src_repo[$a]:-}" ] || die "$manifest:$n: dataset '$a' declared twice"
        src_repo[$a]="$b"; src_commit[$a]="$c"; datasets+=("$a") ;;
      file)
        [[ "$a" =~ ^[0-9a-f]{64}$ && "$b" =~ ^[0-9]+$ && "$c" =~ $safe_path && "$d" =~ $safe_path && -z "$e" ]] ||
          die "$manifest:$n: expected 'file SHA256 SIZE LOCAL_PATH UPSTREAM_PATH'"
        [[ "/$c/" != */../* && "/$d/" != */../* ]] || die "$manifest:$n: '..' in a path"
        [ -n "${src_repo[${c%%/*}]:-}" ] || die "$manifest:$n: $c: no 'source ${c%%/*} ...' line before it"
        [ -z "${f_sha[$c]:-}" ] || die "$manifest:$n: $c listed twice"
        f_sha[$c]="$a"; f_size[$c]="$b"; f_up[$c]="$d"; files+=("$c") ;;
      *) die "$manifest:$n: unknown line kind '$kind'" ;;
    esac
  done < "$manifest"
  [ ${#datasets[@]} -gt 0 ] || die "$manifest: no 'source' lines"
}

# ---- Verification ----
# verify_dataset DIR NAME: checks DIR/NAME against the manifest, appends one line per
# problem ("missing: ...", "differs: ...", "extra: ...") to `problems`, counts below.
problems=() n_missing=0 n_differ=0 n_extra=0 n_ok=0 b_ok=0
problem() { problems+=("$1: $2"); }
verify_dataset() {
  local dir="$1" ds="$2" f p
  local want=()
  for f in "${files[@]}"; do [ "${f%%/*}" = "$ds" ] && want+=("$f"); done
  if [ ! -d "$dir/$ds" ]; then
    problem missing "$ds/ (the whole dataset, ${#want[@]} files)"
    n_missing=$((n_missing + ${#want[@]})); return 0
  fi
  local -A present=()
  while IFS= read -r -d '' p; do present["$p"]=1; done < <(cd "$dir" && find "$ds" ! -type d -print0)
  local to_hash=()
  for f in "${want[@]}"; do
    if [ -z "${present[$f]:-}" ]; then
      problem missing "$f"; n_missing=$((n_missing + 1))
    elif [ ! -f "$dir/$f" ]; then
      problem differs "$f: not a regular file"; n_differ=$((n_differ + 1))
    else
      local size; size="$(stat -c %s "$dir/$f")"
      if [ "$size" != "${f_size[$f]}" ]; then
        problem differs "$f: $size B, the manifest says ${f_size[$f]} B"; n_differ=$((n_differ + 1))
      else
        to_hash+=("$f")
      fi
    fi
    unset 'present[$f]'
  done
  if [ ${#to_hash[@]} -gt 0 ]; then
    local sum name
    while read -r sum name; do
      if [ "$sum" = "${f_sha[$name]}" ]; then
        n_ok=$((n_ok + 1)); b_ok=$((b_ok + f_size[$name]))
      else
        problem differs "$name: sha256 $sum, the manifest says ${f_sha[$name]}"; n_differ=$((n_differ + 1))
      fi
    done < <(cd "$dir" && sha256sum -- "${to_hash[@]}")
  fi
  if [ ${#present[@]} -gt 0 ]; then
    while IFS= read -r p; do problem extra "$p"; n_extra=$((n_extra + 1)); done \
      < <(printf '%s\n' "${!present[@]}" | LC_ALL=C sort)
  fi
}

# ---- Fetching one dataset's files into STAGE/NAME ----
fetch_dataset() {  # NAME WORK STAGE
  local ds="$1" work="$2" stage="$3" f
  local repo="${src_repo[$ds]}" var="VSGRASP_DATA_COMMIT_${1^^}"
  local commit="${!var:-${src_commit[$ds]}}"
  local url="$git_base/$repo.git" g="$work/git-$ds"
  local want=() ups=() bytes=0
  for f in "${files[@]}"; do
    [ "${f%%/*}" = "$ds" ] || continue
    want+=("$f"); ups+=("/${f_up[$f]}"); bytes=$((bytes + f_size[$f]))
  done
  [ ${#want[@]} -gt 0 ] || die "$ds: the manifest lists no files of it"
  echo "$ds: ${#want[@]} files, $(mb "$bytes"), from $repo@$commit"
  export GIT_TERMINAL_PROMPT=0   # a missing repository is an error, not a password prompt
  local -a gitc=(git -C "$g" -c advice.detachedHead=false -c core.autocrlf=false)
  git init -q "$g"
  "${gitc[@]}" remote add origin "$url"
  if ! "${gitc[@]}" fetch -q --no-tags --depth 1 --filter=blob:none origin "$commit" 2> "$work/git.err"; then
    die "$ds: cannot fetch $repo@$commit from $url: $(last_err "$work/git.err")"
  fi
  local got; got="$("${gitc[@]}" rev-parse FETCH_HEAD)"
  # A sparse checkout of just these paths: one batched download of their blobs.
  printf '%s\n' "${ups[@]}" | LC_ALL=C sort -u | "${gitc[@]}" sparse-checkout set --no-cone --stdin
  if ! "${gitc[@]}" checkout -q "$got" 2> "$work/git.err"; then
    die "$ds: cannot check out $repo@$got from $url: $(last_err "$work/git.err")"
  fi
  # The bytes as committed (no line-ending or LFS filters), each to its local path.
  for f in "${want[@]}"; do
    "${gitc[@]}" cat-file -e "$got:${f_up[$f]}" 2> /dev/null ||
      die "$f: its upstream file ${f_up[$f]} is not in $repo@$got"
    mkdir -p "$stage/$(dirname "$f")"
    "${gitc[@]}" cat-file blob "$got:${f_up[$f]}" > "$stage/$f"
  done
  rm -rf "$g"
}

# ---- Modes ----
reset_counts() { problems=() n_missing=0 n_differ=0 n_extra=0 n_ok=0 b_ok=0; }
n_problems() { echo $((n_missing + n_differ + n_extra)); }

cmd_verify() {  # DIR SELECTED...
  local dir="$1" ds t0 secs; shift
  [ -d "$dir" ] || die "$dir: no such folder"
  t0="$(date +%s.%N)"
  reset_counts
  for ds in "$@"; do verify_dataset "$dir" "$ds"; done
  secs="$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')"
  if [ "$(n_problems)" -gt 0 ]; then
    printf '%s\n' "${problems[@]}"
    echo "verify: $dir: $n_missing missing, $n_differ differing, $n_extra extra; $n_ok files match (datasets: $*)"
    return 1
  fi
  echo "verify: $dir: OK, $n_ok files, $b_ok B ($(mb "$b_ok")) match the manifest (datasets: $*) in $secs s"
}

cmd_fetch() {  # DEST SELECTED...
  local dest="$1" ds f; shift
  command -v git > /dev/null || die "git is needed to fetch (apt-get install git)"
  mkdir -p "$(dirname "$dest")"
  dest="$(cd "$(dirname "$dest")" && pwd)/$(basename "$dest")"
  [ ! -e "$dest" ] || [ -d "$dest" ] || die "$dest: exists and is not a folder"
  # What is there already: a complete dataset is skipped, anything else stops us
  # before any download.
  local todo=()
  for ds in "$@"; do
    if [ -e "$dest/$ds" ]; then
      reset_counts
      verify_dataset "$dest" "$ds"
      if [ "$(n_problems)" -eq 0 ]; then echo "$ds: already complete in $dest, skipped"; continue; fi
      printf "$prog: %s\n" "${problems[@]}" >&2
      die "$dest/$ds exists and does not match the manifest (above); nothing was fetched. Move it away and run again"
    fi
    todo+=("$ds")
  done
  [ ${#todo[@]} -gt 0 ] || { echo "fetch: $dest: nothing to do"; return 0; }
  # Everything goes to a temporary folder beside DEST (same file system, so the
  # final moves are renames), removed on every exit.
  work="$(mktemp -d "$(dirname "$dest")/.vsgrasp-data-fetch.XXXXXX")" ||
    die "$(dirname "$dest"): cannot make a temporary folder there"
  trap 'rm -rf "$work"' EXIT
  mkdir "$work/stage"
  for ds in "${todo[@]}"; do fetch_dataset "$ds" "$work" "$work/stage"; done
  reset_counts
  for ds in "${todo[@]}"; do verify_dataset "$work/stage" "$ds"; done
  if [ "$(n_problems)" -gt 0 ]; then
    printf "$prog: %s\n" "${problems[@]}" >&2
    die "the files above do not match the manifest $manifest; nothing was written to $dest"
  fi
  mkdir -p "$dest"
  for ds in "${todo[@]}"; do mv "$work/stage/$ds" "$dest/$ds"; done
  echo "fetch: $dest: ${todo[*]}: $n_ok files, $(mb "$b_ok"), sizes and sha256 checked"
}

cmd_list() {
  local ds f n b
  for ds in "${datasets[@]}"; do
    n=0 b=0
    for f in "${files[@]}"; do [ "${f%%/*}" = "$ds" ] && { n=$((n + 1)); b=$((b + f_size[$f])); }; done
    printf '%-8s %-24s %s  %3d files  %s\n' "$ds" "${src_repo[$ds]}" "${src_commit[$ds]}" "$n" "$(mb "$b")"
  done
}

cmd_make_manifest() {  # DIR
  local dir="$1" line name repo commit f up sum size
  [ -d "$dir" ] || die "$dir: no such folder"
  echo "# vsgrasp datasets: sha256 manifest, made by scripts/fetch_datasets.sh --make-manifest"
  echo "# (README \"Datasets\"). Read by fetch_datasets.sh to fetch and to --verify."
  echo "#   source NAME OWNER/REPO COMMIT          a dataset (folder NAME/) and its git source"
  echo "#   file SHA256 SIZE LOCAL_PATH UPSTREAM_PATH  one file: LOCAL_PATH under the data"
  echo "#        folder, UPSTREAM_PATH in the source repository at COMMIT; SIZE in bytes"
  for line in "${make_sources[@]}"; do
    read -r name repo commit <<< "$line"
    [ -d "$dir/$name" ] || die "$dir/$name: no such folder (a manifest is made from a complete data folder)"
    echo "source $name $repo $commit"
    while IFS= read -r f; do
      [[ "$f" =~ $safe_path ]] || die "$f: a name the manifest cannot hold (only A-Z a-z 0-9 . _ - and /)"
      up="$(upstream_path "$f")"
      [ -n "$up" ] || die "$f: no upstream path known for it (add it to upstream_path in $0)"
      size="$(stat -c %s "$dir/$f")"
      sum="$(cd "$dir" && sha256sum -- "$f")"; sum="${sum%% *}"
      echo "file $sum $size $f $up"
    done < <(cd "$dir" && find "$name" -type f | LC_ALL=C sort)
  done
}

where() {
  if [ -n "${VSGRASP_DATA:-}" ]; then echo "$VSGRASP_DATA"
  elif [ -d "$here/../../shared/data" ]; then (cd "$here/../../shared/data" && pwd)
  else echo "$default_dest"; fi
}

mode=fetch dir="" only=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h | --help) usage; exit 0 ;;
    --only) [ $# -ge 2 ] || die "--only needs a dataset name"; IFS=, read -ra parts <<< "$2"; only+=("${parts[@]}"); shift 2 ;;
    --only=*) IFS=, read -ra parts <<< "${1#--only=}"; only+=("${parts[@]}"); shift ;;
    --manifest) [ $# -ge 2 ] || die "--manifest needs a file"; manifest="$2"; shift 2 ;;
    --verify | --make-manifest)
      [ $# -ge 2 ] || die "$1 needs a folder"; mode="${1#--}"; dir="$2"; shift 2 ;;
    --where) mode=where; shift ;;
    --list) mode=list; shift ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) [ -z "$dir" ] || die "one DEST only ('$dir' and '$1')"; dir="$1"; shift ;;
  esac
done

case "$mode" in
  where) where; exit 0 ;;
  make-manifest) cmd_make_manifest "$dir"; exit 0 ;;
esac
load_manifest
selected=()
if [ ${#only[@]} -eq 0 ]; then
  selected=("${datasets[@]}")
else
  for ds in "${datasets[@]}"; do   # manifest order, each once
    for o in "${only[@]}"; do [ "$o" = "$ds" ] && { selected+=("$ds"); break; }; done
  done
  for o in "${only[@]}"; do
    [ -n "${src_repo[$o]:-}" ] || die "--only: unknown dataset '$o' (the manifest has: ${datasets[*]})"
  done
fi
case "$mode" in
  list) cmd_list ;;
  verify) cmd_verify "$dir" "${selected[@]}" ;;
  fetch) cmd_fetch "${dir:-${VSGRASP_DATA:-$default_dest}}" "${selected[@]}" ;;
esac
