#!/usr/bin/env python3
"""A TCP relay that holds every chunk for a fixed delay in each direction.

`scripts/fleet-netns.sh` puts it between the robots' namespace and the fleet's router when the
kernel has no `sch_netem` (tc's delay): the robots then talk to the router over a real network
stack with the delay added in user space. Usage: delay_relay.py LISTEN_HOST:PORT TARGET_HOST:PORT
DELAY_MS.
"""
import asyncio
import sys


async def pump(reader, writer, delay):
    loop = asyncio.get_running_loop()
    try:
        while True:
            data = await reader.read(65536)
            if not data:
                break
            # Each chunk leaves `delay` after it arrived, in order, without holding the reader.
            due = loop.time() + delay
            loop.call_at(due, writer.write, data)
        await asyncio.sleep(delay)
    finally:
        writer.close()


async def main():
    listen, target, delay_ms = sys.argv[1], sys.argv[2], float(sys.argv[3])
    lhost, lport = listen.rsplit(":", 1)
    thost, tport = target.rsplit(":", 1)
    delay = delay_ms / 1000.0

    async def handle(reader, writer):
        try:
            up_reader, up_writer = await asyncio.open_connection(thost, int(tport))
        except OSError as e:
            # The router is not up yet (or gone): the client sees a closed link and retries.
            print(f"delay_relay: {target}: {e}", file=sys.stderr)
            writer.close()
            return
        try:
            await asyncio.gather(pump(reader, up_writer, delay), pump(up_reader, writer, delay))
        except OSError:
            up_writer.close()
            writer.close()

    server = await asyncio.start_server(handle, lhost, int(lport))
    async with server:
        await server.serve_forever()


if __name__ == "__main__":
    asyncio.run(main())
