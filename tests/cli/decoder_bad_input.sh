#!/bin/bash
# parke-dec on hostile input (tests/crashers/NAME.ERR.parke and files made
# here): it never crashes or hangs, names the offset and the reason, leaves no
# output file behind when it fails, exits 1 when the stream is unusable, and
# with --strict exits 1 on any damage.
# usage: decoder_bad_input.sh BINDIR   (env PARKE_SOURCE_DIR: the source tree)
set -u
dec=$1/parke-dec
src=${PARKE_SOURCE_DIR:-$(dirname "$0")/../..}
crashers=$src/tests/crashers
vectors=$src/tests/conformance
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# run RC FILE [ARGS...]: parke-dec FILE -o out.y4m ARGS exits RC, no signal
run() {
    local want=$1 file=$2; shift 2
    rm -f "$tmp/out.y4m"
    timeout 60 "$dec" "$file" -o "$tmp/out.y4m" "$@" >"$tmp/stdout" 2>"$tmp/err"
    local rc=$?
    [ "$rc" -lt 124 ] || fail "$(basename "$file"): killed or timed out (exit $rc)"
    [ "$rc" = "$want" ] || fail "$(basename "$file") $*: exit $rc, want $want: $(head -3 "$tmp/err")"
    if [ "$rc" != 0 ] && [ -e "$tmp/out.y4m" ]; then
        fail "$(basename "$file"): failed but left $tmp/out.y4m"
    fi
    ls "$tmp" | grep -q 'tmp' && fail "$(basename "$file"): a temporary file was left behind"
    return 0
}

# Unusable streams: exit 1 and a reason.
for f in bad_magic.data empty.data truncated_header.data container_version.unsupported \
         au_count.limit frame_width.limit unknown_model.unsupported vertex_count.limit \
         vertex_count_mismatch.data texture_codec.unsupported texture_garbage.data \
         message_too_large.limit model_name_empty.data packet_version.unsupported \
         reserved_flag.unsupported truncated.data; do
    run 1 "$crashers/$f.parke"
    [ -s "$tmp/err" ] || fail "$f: no message"
done
grep -q 'not a parke file' <(timeout 10 "$dec" "$crashers/bad_magic.data.parke" 2>&1) ||
    fail "bad magic is not named"
grep -q 'unsupported container version' <(timeout 10 "$dec" "$crashers/container_version.unsupported.parke" 2>&1) ||
    fail "an unknown container version is not named"
grep -q 'offset 102: packet seq 1 (specific_model.*past the limits' \
    <(timeout 10 "$dec" "$crashers/vertex_count.limit.parke" 2>&1) || fail "the vertex limit is not named with its packet"
grep -q 'offset .*keyframe_texture.*cannot decode the texture' \
    <(timeout 10 "$dec" "$crashers/texture_garbage.data.parke" 2>&1) || fail "an undecodable texture is not named"
grep -q 'truncated packet' <(timeout 10 "$dec" "$crashers/truncated.data.parke" 2>&1) ||
    fail "a truncated file is not named"

# Damaged but usable: decoded (exit 0) with the damage reported; --strict: exit 1.
for f in crc_mismatch.data frames_out_of_range.data frames_reserved_bit.unsupported; do
    run 0 "$crashers/$f.parke"
    grep -q 'offset [0-9]*' "$tmp/err" || fail "$f: the damage is not reported with its offset"
    run 1 "$crashers/$f.parke" --strict
done
grep -q 'CRC mismatch' <(timeout 10 "$dec" "$crashers/crc_mismatch.data.parke" 2>&1) ||
    fail "a CRC mismatch is not named"

# A refused texture patch (mouth_patch.parke damaged) harms no frame: every
# frame decodes, from the keyframe alone.
n_ref=$(grep -c '^frame' "$vectors/mouth_patch.md5")
for f in patch_odd_x.data patch_narrow.limit patch_codec.unsupported patch_flags.unsupported \
         patch_garbage.data; do
    run 0 "$crashers/$f.parke"
    grep -q 'offset [0-9]*: packet seq [0-9]* (texture_patch.*refused' "$tmp/err" ||
        fail "$f: the refused patch is not reported with its packet"
    run 1 "$crashers/$f.parke" --strict
    n=$(timeout 60 "$dec" "$crashers/$f.parke" --md5 2>/dev/null | grep -c '^frame')
    [ "$n" = "$n_ref" ] || fail "$f: $n frames, the clean stream has $n_ref"
done

# The damaged stream still has one frame per frame number (concealment).
n_ref=$(grep -c '^frame' "$vectors/face_lost.md5")
n=$(timeout 60 "$dec" "$crashers/crc_mismatch.data.parke" --md5 2>/dev/null | grep -c '^frame')
[ "$n" = "$n_ref" ] || fail "crc_mismatch: $n frames, the clean stream has $n_ref"

# Garbage between packets, and random bytes: no crash, a clean exit status.
head -c 3000 /dev/urandom >"$tmp/noise"
cut=$(( $(stat -c %s "$vectors/talk.parke") - 250 ))
{ head -c $cut "$vectors/talk.parke"; cat "$tmp/noise"; tail -c +$((cut + 1)) "$vectors/talk.parke"; } >"$tmp/garbage.parke"
run 0 "$tmp/garbage.parke"
{ printf 'PARKE\001\000\000'; cat "$tmp/noise"; } >"$tmp/random.parke"
run 1 "$tmp/random.parke"
run 1 /dev/null
run 1 "$tmp/does-not-exist.parke"

echo "decoder_bad_input: $fails failures"
[ "$fails" = 0 ]
