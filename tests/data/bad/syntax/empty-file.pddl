; expect error at end: expected '('
