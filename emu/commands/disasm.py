"""mm5 disasm: disassemble a raw binary, an Intel HEX file or a /CMD file (emu/z80/disasm.py)."""

NAME = "disasm"
HELP = """Disassemble a program image with addresses, bytes and T-states.
The format (raw binary, Intel HEX, TRS-80 /CMD) is read from the content; --format forces it.
Example: mm5 disasm driver.bin --org 7000H --symbols driver.sym --data TABP-70BBH"""


def add_arguments(parser):
    from emu.common.files import input_path
    from tools.objformats import IMAGE_FORMATS, MAX_IMAGE_FILE_BYTES

    parser.add_argument("file", metavar="FILE", type=input_path,
                        help="raw binary, Intel HEX or /CMD file")
    parser.add_argument("--format", choices=IMAGE_FORMATS, default="auto",
                        help="auto: detected from the content (default); raw: bytes loaded at "
                             "--org; hex: Intel HEX; cmd: TRS-80 /CMD")
    parser.add_argument("--org", metavar="ADDR", default=None,
                        help="load address of a raw binary's first byte (default 0); HEX and "
                             "/CMD files carry their own")
    parser.add_argument("--length", metavar="N", default=None,
                        help="disassemble only the first N bytes (10, 0AH, 0x0A ...)")
    parser.add_argument("--symbols", metavar="FILE", type=input_path,
                        help="label addresses from a symbol file (mm5 asm --symbols writes one)")
    parser.add_argument("--data", metavar="ADDR-ADDR", action="append", default=[],
                        help="an address range (inclusive; names from --symbols allowed) to show "
                             "as DEFB data, not code; repeatable")
    parser.add_argument("--max-input-bytes", metavar="N", default=str(MAX_IMAGE_FILE_BYTES),
                        help=f"refuse a file larger than N bytes (default {MAX_IMAGE_FILE_BYTES})")


def _number(option: str, text: str, symbols: dict | None = None) -> int:
    from emu.common.errors import UserError
    from emu.common.numbers import parse_int

    names = {name: addr for addr, name in (symbols or {}).items()}
    if text.strip().upper() in names:
        return names[text.strip().upper()]
    try:
        return parse_int(text)
    except ValueError as exc:
        raise UserError(f"{option}: not a number: {text!r} ({exc}; e.g. 188, 0BCH, 0xBC)") from None


def parse_range(text: str, symbols: dict | None = None) -> tuple[int, int]:
    from emu.common.errors import UserError

    first, sep, last = text.partition("-")
    if not sep or not first.strip() or not last.strip():
        raise UserError(f"--data: expected ADDR-ADDR (e.g. 70B4H-70BBH), not {text!r}")
    lo, hi = _number("--data", first, symbols), _number("--data", last, symbols)
    if not (0 <= lo <= hi <= 0xFFFF):
        raise UserError(f"--data: {text!r} is not a range within 0000H-FFFFH (first <= last)")
    return lo, hi


def run(args) -> int:
    from emu.common.errors import UserError
    from emu.common.symbols import read_symbol_file
    from emu.z80.disasm import listing
    from tools.assemble import parse_address_argument
    from tools.objformats import load_image

    org = None if args.org is None else parse_address_argument("--org", args.org)
    max_bytes = _number("--max-input-bytes", args.max_input_bytes)
    if max_bytes <= 0:
        raise UserError("--max-input-bytes: must be positive")
    length = None
    if args.length is not None:
        length = _number("--length", args.length)
    symbols = None
    if args.symbols:
        symbols = read_symbol_file(args.symbols).by_address()
    ranges = [parse_range(text, symbols) for text in args.data]
    image = load_image(args.file, args.format, org, max_bytes, default_org=0, length=length)
    out = []
    remaining = length
    runs = image.merged()
    for i, (addr, data) in enumerate(runs):
        if remaining is not None:
            data = data[:remaining]
            remaining -= len(data)
        if not data:
            break
        if len(runs) > 1:
            out.append(f"; {image.format} block {addr:04X}H-{addr + len(data) - 1:04X}H "
                       f"({len(data)} bytes)\n")
        out.append(listing(data, addr, None, symbols, ranges))
    if image.entry is not None and image.format != "raw":
        out.append(f"; entry {image.entry:04X}H\n")
    print("".join(out), end="")
    return 0
