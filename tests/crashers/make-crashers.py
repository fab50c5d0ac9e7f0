#!/usr/bin/env python3
"""Make the hand-written crashers: damaged copies of a conformance vector,
each named NAME.ERR.parke where ERR is the error the decoder must end with
(data, limit, unsupported; tests/fuzz/fuzz_decoder.c --expect).  Fuzzer
findings are added as files next to them.  Run from anywhere:

    tests/crashers/make-crashers.py
"""
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.join(HERE, "..", "conformance", "face_lost.parke")
PATCH_SRC = os.path.join(HERE, "..", "conformance", "mouth_patch.parke")


def packets(data):
    """(offset, header bytes, payload, type) of every packet of a file."""
    out, pos = [], 8
    while pos + 17 <= len(data):
        flags, ptype = data[pos + 2] & 15, data[pos + 3]
        hs = 17 if flags & 1 else 13
        plen = struct.unpack(">H", data[pos + 11:pos + 13])[0]
        out.append([bytearray(data[pos:pos + hs]), bytearray(data[pos + hs:pos + hs + plen]), ptype])
        pos += hs + plen + 4
    return out


def build(pkts, fix_length=True):
    b = bytearray(b"PARKE\x01\x00\x00")
    for hdr, payload, _ in pkts:
        if fix_length:
            hdr[11:13] = struct.pack(">H", len(payload))
        body = bytes(hdr) + bytes(payload)
        b += body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
    return b


def first(pkts, ptype):
    return next(p for p in pkts if p[2] == ptype)


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data)


def main():
    src = open(SRC, "rb").read()
    P = lambda: packets(src)

    write("bad_magic.data.parke", b"PARKX" + src[5:])
    write("container_version.unsupported.parke", src[:5] + b"\x02" + src[6:])
    write("empty.data.parke", b"")
    write("truncated_header.data.parke", src[:5])
    write("truncated.data.parke", src[:len(src) // 2 + 3])

    b = bytearray(src)
    fr = [p for p in P() if p[2] == 4]
    off = src.index(bytes(fr[1][0]))
    b[off + 14] ^= 0x40                      # a payload byte, CRC not updated
    write("crc_mismatch.data.parke", bytes(b))

    p = P(); first(p, 1)[0][2] = 0x20 | (first(p, 1)[0][2] & 15)   # packet version 2
    write("packet_version.unsupported.parke", build(p))
    p = P(); first(p, 1)[0][2] |= 0x02       # a reserved packet flag
    write("reserved_flag.unsupported.parke", build(p))

    write("length_past_packet.data.parke", _length_past(src))

    p = P(); first(p, 1)[1][12] = 0         # model_name_length 0
    write("model_name_empty.data.parke", build(p))
    p = P(); sh = first(p, 1)[1]; sh[13] ^= 0x20  # model name changes case: unknown model
    write("unknown_model.unsupported.parke", build(p))
    p = P(); sh = first(p, 1)[1]; n = sh[12]; sh[13 + n + 4] = 65  # num_aus past 64
    write("au_count.limit.parke", build(p))
    p = P(); sh = first(p, 1)[1]; sh[0:2] = struct.pack(">H", 8192)   # frame_width past 4096
    write("frame_width.limit.parke", build(p))
    p = P(); sm = first(p, 2)[1]; sm[0:2] = struct.pack(">H", 5000)  # vertices past 4096
    write("vertex_count.limit.parke", build(p))
    p = P(); sm = first(p, 2)[1]; sm[0:2] = struct.pack(">H", 100)   # not the model's count
    write("vertex_count_mismatch.data.parke", build(p))

    p = P()
    tex = [q for q in p if q[2] == 3]
    tex[0][1][0] = 7                          # codec_id 7
    write("texture_codec.unsupported.parke", build(p))
    p = P()
    tex = [q for q in p if q[2] == 3]
    for q in tex:                             # the coded picture replaced by garbage
        for i in range(5 if q is tex[0] else 0, len(q[1])):
            q[1][i] = (i * 131 + 7) & 0xFF
    write("texture_garbage.data.parke", build(p))

    p = P(); g = [q for q in p if q[2] == 4][0][1]; g[0] |= 0x01      # reserved_zero = 1
    write("frames_reserved_bit.unsupported.parke", build(p))
    p = P(); g = [q for q in p if q[2] == 4][0][1]
    g[1:] = b"\xff" * (len(g) - 1) + b"\xff" * 8       # residuals past the range
    write("frames_out_of_range.data.parke", build(p))

    p = P()
    h = first(p, 3)[0]                        # a fragment announcing a 77 MB message
    if h[2] & 1:
        h[15:17] = struct.pack(">H", 65535)
    write("message_too_large.limit.parke", build(p))

    _patch_crashers()


def _patch_fields(patch, num_aus):
    """Bit offset of patch_x in a texture_patch payload: after 6 + num_aus
    se(v) parameters (docs/bitstream.md 1.3, 5.10)."""
    pos = 0
    bit = lambda i: (patch[i >> 3] >> (7 - (i & 7))) & 1
    for _ in range(6 + num_aus):
        lz = 0
        while not bit(pos + lz):
            lz += 1
        pos += 2 * lz + 1
    return pos


def _set_bits(buf, pos, n, value):
    for i in range(n):
        b = (value >> (n - 1 - i)) & 1
        byte, sh = (pos + i) >> 3, 7 - ((pos + i) & 7)
        buf[byte] = (buf[byte] & ~(1 << sh)) | (b << sh)


def _patch_crashers():
    """Damaged texture patches (type 8) of the mouth_patch vector: each is
    refused with the error named, and the frames still decode."""
    src = open(PATCH_SRC, "rb").read()
    P = lambda: packets(src)
    sh = first(P(), 1)[1]
    num_aus = sh[12 + 1 + sh[12] + 4]
    x = _patch_fields(first(P(), 8)[1], num_aus)

    p = P(); pt = first(p, 8)[1]
    _set_bits(pt, x, 16, 1)                   # patch_x odd
    write("patch_odd_x.data.parke", build(p))
    p = P(); pt = first(p, 8)[1]
    _set_bits(pt, x + 32, 16, 8)              # patch_w below 16
    write("patch_narrow.limit.parke", build(p))
    p = P(); pt = first(p, 8)[1]
    _set_bits(pt, x + 64, 8, 9)               # codec_id 9
    write("patch_codec.unsupported.parke", build(p))
    p = P(); pt = first(p, 8)[1]
    _set_bits(pt, x + 72, 8, 1)               # a reserved patch flag
    write("patch_flags.unsupported.parke", build(p))
    p = P(); pt = first(p, 8)[1]
    start = (x + 80 + 7) // 8 + 4             # past the AV1 sequence header's start
    for i in range(start, len(pt)):
        pt[i] = (i * 151 + 3) & 0xFF
    write("patch_garbage.data.parke", build(p))


def _length_past(src):
    """The first packet's payload_length runs past the end of the file."""
    b = bytearray(src[:8 + 13 + 10])
    b[8 + 11:8 + 13] = struct.pack(">H", 1000)
    return bytes(b)


if __name__ == "__main__":
    main()
