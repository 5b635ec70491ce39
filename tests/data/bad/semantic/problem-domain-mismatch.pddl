; problem of _blocks.pddl
; expect error at "blocks": problem 'p1' is for domain 'blocks', but the domain file defines 'bw'
(define (problem p1)
  (:domain blocks)
  (:objects a b c - block)
  (:init (clear a) (clear b) (ontable a) (on b c) (handempty)
         (= (total-cost) 0) (= (weight a) 1) (= (weight b) 2) (= (weight c) 3))
  (:goal (and (on a b) (not (clear c))))
  (:metric minimize (total-cost)))
