"""Reads nbar MCAP recordings with the official Python reader, checking CRCs; validates every JSON
message against its channel's JSON Schema and decodes every protobuf message through the
`FileDescriptorSet` its channel's schema holds (`mcap-protobuf-support`); with `PATH:zstd` or `PATH:none`, checks that every
chunk has that compression (zstd chunks are decompressed through the `zstandard` package)."""
import json
import sys

import jsonschema
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

# A path may end in `:zstd` or `:none`: the compression every chunk must have.
for arg in sys.argv[1:]:
    path, wanted = arg, None
    for c in ("zstd", "none"):
        if arg.endswith(":" + c):
            path, wanted = arg[: -len(c) - 1], c
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        validators = {
            sid: jsonschema.Draft202012Validator(json.loads(s.data))
            for sid, s in summary.schemas.items()
            if s.encoding == "jsonschema"
        }
        protobuf = DecoderFactory()
        counts = {}
        last = -1
        for schema, channel, message in reader.iter_messages():
            if schema.encoding == "protobuf":
                assert channel.message_encoding == "protobuf", channel
                decoded = protobuf.decoder_for("protobuf", schema)(message.data)
                assert type(decoded).DESCRIPTOR.full_name == schema.name, schema.name
            else:
                assert channel.message_encoding == "json" and schema.encoding == "jsonschema", channel
                validators[schema.id].validate(json.loads(message.data))
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert message.log_time >= last, f"{path}: log times go backwards"
            last = message.log_time
        attachments = list(reader.iter_attachments())
        metadata = list(reader.iter_metadata())
    assert counts.get("/nbar/state", 0) > 0 and counts["/nbar/state"] == counts.get("/nbar/scene"), counts
    assert len(attachments) == 1 and attachments[0].media_type == "application/json", attachments
    json.loads(attachments[0].data)
    assert any(m.name == "nbar" and m.metadata.get("version") for m in metadata), metadata
    compression = set()
    records = 0
    with open(path, "rb") as f:
        for r in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
            records += 1
            if type(r).__name__ == "Chunk":
                compression.add(r.compression or "none")
    assert wanted is None or compression == {wanted}, f"{path}: chunks {compression}, {wanted} expected"
    print(f"{path}: python mcap OK: {counts}, {len(attachments)} attachment, {records} records, chunks {sorted(compression)}")
