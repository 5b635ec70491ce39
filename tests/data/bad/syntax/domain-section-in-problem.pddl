; input: problem
; expect error at ":predicates": ':predicates' is a section of a domain, not of a problem
(define (problem p1)
  (:domain bw)
  (:predicates (p))
  (:objects a b c - block)
  (:init (clear a) (clear b) (ontable a) (on b c) (handempty)
         (= (total-cost) 0) (= (weight a) 1) (= (weight b) 2) (= (weight c) 3))
  (:goal (and (on a b) (not (clear c))))
  (:metric minimize (total-cost)))
