"""Draws what an nbar MCAP recording carries, decoded with the official reader and its protobuf
support alone: the `/nbar/scene` messages (the links' line list and the joints' spheres, as
Foxglove's 3D panel draws them) at a dozen steps of the run, the last one bold, and a joint's path
from the `/nbar/state` messages: `picture.py REC.mcap JOINT OUT.png`."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

path, joint, out = sys.argv[1:4]
scenes, trace = [], []
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, decoded in reader.iter_decoded_messages():
        if channel.topic == "/nbar/scene":
            scenes.append(decoded.entities[0])
        else:
            j = next(j for j in decoded.joints if j.name == joint)
            trace.append((j.x, j.y))
assert scenes and trace, "an empty recording"
fig, ax = plt.subplots(figsize=(7, 5), dpi=110)
picked = scenes[:: max(1, len(scenes) // 12)]
for k, e in enumerate(picked + [scenes[-1]]):
    last = k == len(picked)
    line = e.lines[0]
    for a, b in zip(line.indices[::2], line.indices[1::2]):
        p, q = line.points[a], line.points[b]
        ax.plot([p.x, q.x], [p.y, q.y], color=(0.2, 0.4, 0.8), lw=2.5 if last else 0.8, alpha=1 if last else 0.25)
    if last:
        for s in e.spheres:
            c = s.color
            ax.scatter([s.pose.position.x], [s.pose.position.y], s=40, color=(c.r, c.g, c.b), zorder=3)
ax.plot(*zip(*trace), color=(0.85, 0.3, 0.1), lw=1, label=f"{joint} from /nbar/state")
ax.set_aspect("equal")
ax.legend(loc="upper right", fontsize=8)
ax.set_title(f"{len(scenes)} scenes and states decoded from {path.split('/')[-1]}", fontsize=9)
fig.tight_layout()
fig.savefig(out, metadata={"Software": None})
print(f"{out}: {len(scenes)} scenes drawn from the recording")
