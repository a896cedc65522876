"""A Foxglove WebSocket client (subprotocol foxglove.sdk.v1, the one the foxglove crate 0.30
negotiates; its messages are those of foxglove.websocket.v1) for tests/monitor_foxglove.rs:
subscribes to one topic of `rt-node monitor --foxglove` and prints, for the given seconds, the
channel's schema (one `schema` line) and then every message's payload, one JSON per line."""

import asyncio
import json
import struct
import sys

import websockets


async def main(url, topic, seconds):
    async with websockets.connect(
        url, subprotocols=["foxglove.sdk.v1"], max_size=None
    ) as socket:
        channel = None
        while channel is None:
            message = json.loads(await socket.recv())
            if message.get("op") == "advertise":
                channel = next((c for c in message["channels"] if c["topic"] == topic), None)
        print(json.dumps({"schema": channel}), flush=True)
        subscription = 1
        await socket.send(json.dumps(
            {"op": "subscribe", "subscriptions": [{"id": subscription, "channelId": channel["id"]}]}
        ))
        loop = asyncio.get_running_loop()
        end = loop.time() + seconds
        lines = []
        while (left := end - loop.time()) > 0:
            try:
                data = await asyncio.wait_for(socket.recv(), left)
            except asyncio.TimeoutError:
                break
            # MessageData: opcode 0x01, subscription id (u32 LE), log time (u64 LE), payload.
            if isinstance(data, bytes) and data[0] == 0x01:
                (sub,) = struct.unpack_from("<I", data, 1)
                if sub == subscription:
                    lines.append(data[13:].decode())
        sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    asyncio.run(main(sys.argv[1], sys.argv[2], float(sys.argv[3])))
