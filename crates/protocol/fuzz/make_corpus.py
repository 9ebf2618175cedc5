#!/usr/bin/env python3
"""Writes the seed corpus from a simulated session (see README.md):

    inkine sim --out /tmp/sim --gestures 1
    python3 make_corpus.py /tmp/sim

Real cards cut to a few dozen blocks, clean and with the damage the decoder
must survive, so that the fuzzer starts from valid blocks (CRCs right)
instead of having to find the magic and a CRC by chance."""
import os, sys

B = 512
sim = sys.argv[1]
here = os.path.dirname(os.path.abspath(__file__))
image_dir = os.path.join(here, "seeds", "decode_image")
frame_dir = os.path.join(here, "seeds", "decode_frame")
os.makedirs(image_dir, exist_ok=True)
os.makedirs(frame_dir, exist_ok=True)

def card(name, first, n):
    with open(os.path.join(sim, name), "rb") as f:
        data = f.read()
    return data[first * B:(first + n) * B]

def put(name, data):
    with open(os.path.join(image_dir, name), "wb") as f:
        f.write(data)

hand = card("node1-hand.img", 0, 24)
put("hand-start", hand)
put("forearm-middle", card("node2-forearm.img", 60, 24))
put("rig-static-start", card("node1-rig-static.img", 0, 16))
flipped = bytearray(hand)
flipped[3 * B + 200] ^= 0x04
flipped[6 * B + 1] ^= 0x80  # in the magic
put("hand-flipped-bits", bytes(flipped))
# blocks 5 and 6 torn: the writes cut short, the next block at once
put("hand-torn", hand[:5 * B + 100] + hand[6 * B:6 * B + 300] + hand[7 * B:])
# blocks 8..11 written twice, 14 and 13 swapped
put("hand-duplicated-reordered",
    hand[:12 * B] + hand[8 * B:12 * B] + hand[12 * B:13 * B] + hand[14 * B:15 * B]
    + hand[13 * B:14 * B] + hand[15 * B:])
# a zeroed sector inside, then erased card and a truncated tail
put("hand-blank-inside-erased-after",
    hand[:4 * B] + bytes(B) + hand[5 * B:16 * B] + b"\xff" * (3 * B) + hand[16 * B:16 * B + 77])
# bytes inserted and garbage appended
put("hand-shifted-garbage",
    hand[:2 * B] + b"garbage!!" + hand[2 * B:16 * B]
    + bytes((i * 7919 + 13) % 251 for i in range(2000)))

with open(os.path.join(here, "..", "tests", "golden", "frames.hex")) as f:
    for line in f:
        if line.startswith("#") or not line.strip():
            continue
        name, hexed = line.split()[:2]
        with open(os.path.join(frame_dir, name), "wb") as out:
            out.write(bytes.fromhex(hexed))
