"""The block passes that work on the block IR (emu/z80/ir.py): each a
function from a list of statements to a list of statements, in a module of
its own.  emu/z80/blocks.py runs those that BlockOptions turns on."""
