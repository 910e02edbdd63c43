import re, struct, zlib
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from cryptography.hazmat.primitives import serialization as s
# The 2x1x1 worked example of table-format.md, from policy-runtime/tests/golden.rs.
src = open('../../golden.rs').read()
body = src[src.index('const EXAMPLE'):src.index('];')]
body = body[body.index('= [')+3:]
body = re.sub(r'//.*', '', body)
table = bytes(int(x,16) for x in re.findall(r'0x([0-9A-Fa-f]{2})\b', body))
assert len(table) == 121 and zlib.crc32(table[:-4]) == int.from_bytes(table[-4:], 'little')
seed = bytes.fromhex('9d61b19deffd5a60ba844af492ec2cc44449c5697b326919703bac031cae7f60')  # RFC 8032 7.1 TEST 1
sk = Ed25519PrivateKey.from_private_bytes(seed)
pk = sk.public_key().public_bytes(s.Encoding.Raw, s.PublicFormat.Raw)
assert pk.hex() == 'd75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a'
header = b'AESG' + struct.pack('<H', 1) + pk[:8] + struct.pack('<II', 7, len(table))
msg = header + table
sig = sk.sign(msg)
open('table.bin','wb').write(table)
open('message.bin','wb').write(msg)
open('signature.bin','wb').write(sig)
open('signed.bin','wb').write(msg + sig)
open('signing.key','w').write(seed.hex() + '\n')
open('signing.key.pub','w').write(pk.hex() + '\n')
open('public.pem','wb').write(sk.public_key().public_bytes(s.Encoding.PEM, s.PublicFormat.SubjectPublicKeyInfo))
print(len(msg+sig), sig.hex())
