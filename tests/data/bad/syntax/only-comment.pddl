; expect error at end: expected '('
; nothing here
