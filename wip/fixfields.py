import json, sys, subprocess, collections
# usage: fixfields.py cargo-args...
args = sys.argv[1:]
env = dict(__import__('os').environ)
for it in range(6):
    p = subprocess.run(['cargo', 'build', '-j', '2', '--message-format=json'] + args, capture_output=True, text=True, env=env)
    edits = collections.defaultdict(set)
    for line in p.stdout.splitlines():
        try: m = json.loads(line)
        except: continue
        if m.get('reason') != 'compiler-message': continue
        msg = m['message']
        if msg.get('code') and msg['code']['code'] == 'E0609' and ('DeployerStatus' in msg['message'] or 'SupportStatus' in msg['message']):
            sp = [s for s in msg['spans'] if s['is_primary']][0]
            edits[sp['file_name']].add((sp['line_start'], sp['column_start']))
    if not edits: break
    n = 0
    for f, pos in edits.items():
        lines = open(f).read().split('\n')
        for (l, c) in sorted(pos, reverse=True):
            s = lines[l-1]
            lines[l-1] = s[:c-1] + 'vehicle.' + s[c-1:]
            n += 1
        open(f, 'w').write('\n'.join(lines))
    print('iteration', it, 'edits', n)
